"""Where a HICMS training's time goes at K = 3 (``make bench``): per slot of collection, the policy's networks,
its masked-categorical sampling and the env step; per update window, the learner's step; and what a 500-episode
training at ``train.envs=4`` spends on each, from those per-slot and per-window times.

The policy's networks are timed alone (the same modules, the same observations) beside the whole policy,
so the rest of the policy's time is its distributions, sampling and TensorDict plumbing. The env step is
also timed at three times the batch, which is what training three seeds as one batch would cost it.

    python benchmarks/train_profile.py [--envs 4] [--slots 216] [--windows 3] [--threads 1]
"""

from __future__ import annotations

import argparse
import time

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from hicms.algorithms import agent_for
from hicms.config import compose
from hicms.env.cms_env import env_for
from hicms.network.contact_plan import build_contact_plan
from hicms.run_config import check_run


def collect(env, agent, slots: int) -> tuple[dict[str, float], list]:
    """Seconds per slot of each part over ``slots`` slots (after 5 warm-up slots), and the transitions."""
    nets = [(lr.stage.observation, lr.actor.module[0].module) for lr in agent.learner.learners.values()]
    spent = {"policy": 0.0, "policy networks": 0.0, "env step": 0.0, "step_mdp": 0.0}
    frames = []
    td = env.reset()
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        for slot in range(slots + 5):
            t0 = time.perf_counter()
            for key, net in nets:
                net(td.get(key))
            t1 = time.perf_counter()
            td = agent.policy(td)
            t2 = time.perf_counter()
            out = env.step(td)
            t3 = time.perf_counter()
            frames.append(out.clone())
            td = step_mdp(out, keep_other=True)
            t4 = time.perf_counter()
            if slot >= 5:
                for name, dt in zip(spent, (t2 - t1, t1 - t0, t3 - t2, t4 - t3), strict=True):
                    spent[name] += dt
            if bool(out["next", "done"].all()):
                td = env.reset()
    return {k: v / slots for k, v in spent.items()}, frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", type=int, default=4, help="train.envs: scenarios per rollout")
    parser.add_argument("--slots", type=int, default=216, help="timed slots of collection")
    parser.add_argument("--windows", type=int, default=3, help="timed update windows")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = compose(["scenario=k3", "mode=common", "seed=0", f"train.envs={args.envs}"])
    run = check_run(cfg, "train")
    plan = build_contact_plan(run.plan)
    env = env_for(run.plan, run.env, plan, run.root.device, 0, batch_size=args.envs)
    agent = agent_for(run.algorithm, env, 0)
    per_slot, frames = collect(env, agent, args.slots)
    wide = env_for(run.plan, run.env, plan, run.root.device, 0, batch_size=3 * args.envs)
    wide_slot, _ = collect(wide, agent_for(run.algorithm, wide, 0), args.slots // 2)

    window = run.algorithm.a2c.minibatch_slots
    # [B, T] as the collector hands it over (the first frame's root lacks the keys step_mdp carries over)
    keys = set(frames[1].keys(True, True))
    batch = torch.stack([f.select(*keys) for f in frames[1 : window + 1]], 1)
    agent.learner.update(batch)  # warm-up
    started = time.perf_counter()
    for _ in range(args.windows):
        agent.learner.update(batch)
    per_window = (time.perf_counter() - started) / args.windows

    episodes = run.algorithm.a2c.episodes  # the paper's budget
    slots = episodes // args.envs * plan.n_slots
    windows = slots // window
    policy_rest = per_slot["policy"] - per_slot["policy networks"]
    rows = [
        ("policy networks (3 stages)", per_slot["policy networks"], slots),
        ("policy sampling and plumbing", policy_rest, slots),
        ("env step", per_slot["env step"], slots),
        ("step_mdp", per_slot["step_mdp"], slots),
        ("learner update (per window)", per_window, windows),
    ]
    total = sum(t * n for _, t, n in rows)
    print(
        f"K = 3, Mode 1, train.envs={args.envs}, {args.threads} thread(s); {episodes} episodes = {slots} slots "
        f"of collection and {windows} update windows of {window} slots"
    )
    print(f"{'part':<30} {'ms each':>9} {'count':>7} {'s per training':>15} {'share':>6}")
    for name, t, n in rows:
        print(f"{name:<30} {1e3 * t:>9.2f} {n:>7} {t * n:>15.1f} {t * n / total:>6.0%}")
    print(f"{'total':<30} {'':>9} {'':>7} {total:>15.1f}")
    print(
        f"env step at train.envs={3 * args.envs} (three seeds as one batch): {1e3 * wide_slot['env step']:.2f} ms "
        f"per slot, {wide_slot['env step'] / per_slot['env step']:.2f}x the time for 3x the scenarios"
    )


if __name__ == "__main__":
    main()
