"""Env throughput (``make bench``): agent-steps per second, split between env step and a random policy.

Agent-steps = batch size x satellites, per slot. K = 3 (138 satellites, the 216-slot plan) at B = 1, 16, 64;
the mega scenario (5,046 satellites) at B = 1 over a short plan whose mission totals are scaled to its length,
so each slot carries the paper's load. The policy is a masked-uniform sampler (inverse-CDF draw among the
feasible actions, per action key); ``env.check_actions=false`` as in training; two intra-op threads.
Each configuration is timed ``--repeats`` times and the best repeat is reported (the machine is shared:
the spread between repeats is printed so that noise is visible). Target: >= 1,000,000 agent-steps/s for K = 3
at B = 64.

    python benchmarks/bench_env.py [--steps 200] [--repeats 3] [--budget-s 8] [--threads 2] [--device cpu]
                                   [--batches 1,16,64] [--skip-mega]
"""

from __future__ import annotations

import argparse
import os
import time

import torch
from tensordict import TensorDictBase

from hicms.config import compose, plan_config
from hicms.env import CmsEnv, make_env
from hicms.network.contact_plan import build_contact_plan

TARGET = 1_000_000  # agent-steps/s, K = 3 at B = 64
PAPER_SLOTS = 216


def masked_uniform_policy(env: CmsEnv):
    """For every action key, a uniform draw among the feasible actions by inverse CDF: r uniform in
    [1, number feasible], the action is the first whose running count of feasible actions reaches r (one
    random number per agent; about twice as fast as an argmax of uniform noise over the masked actions)."""
    keys = [("cs", "action"), ("ncs", "action")]
    if env.structure == "hierarchical":
        keys.append(("cs", "tms_action"))

    def policy(td: TensorDictBase) -> TensorDictBase:
        for group, name in keys:
            # every mask row has a feasible action (hold, when nothing else is), so rank >= 1 exists
            feasible = td[group, f"{name}_mask"].cumsum(-1, dtype=torch.int32)
            draw = torch.rand(feasible.shape[:-1] + (1,), device=feasible.device)
            rank = (draw * feasible[..., -1:]).int() + 1
            td[group, name] = torch.searchsorted(feasible, rank)[..., 0]
        return td

    return policy


def scaled_totals(scenario: list[str], n_slots: int) -> list[str]:
    """Overrides that scale each domain's mission total (from the scenario's overrides) to a short plan's
    length: the paper's load per satellite and slot. The env takes its mission loads from the configuration,
    so the totals are overrides."""
    scale = n_slots / PAPER_SLOTS
    domains = plan_config(compose(scenario)).scenario.domains.values()
    return [
        f"scenario.domains.{d.name}.missions.common_total={max(1, round(d.missions.common_total * scale))}"
        for d in domains
    ]


def time_run(env: CmsEnv, steps: int, warmup: int, budget_s: float) -> tuple[float, float, int]:
    """Seconds spent in the policy and in ``env.step`` over ``steps`` slots, or fewer (at least 3) when
    ``budget_s`` runs out first; resets excluded. Returns (policy seconds, env seconds, timed slots)."""
    policy = masked_uniform_policy(env)
    td = env.reset()
    policy_s = env_s = 0.0
    timed = 0
    for i in range(warmup + steps):
        if timed >= 3 and policy_s + env_s > budget_s:
            break
        t0 = time.perf_counter()
        td = policy(td)
        t1 = time.perf_counter()
        td = env.step(td)["next"]
        t2 = time.perf_counter()
        if i >= warmup:
            policy_s += t1 - t0
            env_s += t2 - t1
            timed += 1
        if bool(td["done"].any()):
            td = env.reset()
    return policy_s, env_s, timed


def bench(name: str, env: CmsEnv, steps: int, warmup: int, repeats: int, budget_s: float) -> dict:
    agents = env.batch_size[0] * env.plan.n_sats
    runs = [time_run(env, steps, warmup, budget_s) for _ in range(repeats)]
    per_step = [(p + e) / n for p, e, n in runs]
    best = min(range(repeats), key=lambda r: per_step[r])
    policy_s, env_s, n = runs[best]
    rate = agents * n / (policy_s + env_s)
    return {
        "name": name,
        "B": env.batch_size[0],
        "N": env.plan.n_sats,
        "steps": n,
        "env_ms": 1e3 * env_s / n,
        "policy_ms": 1e3 * policy_s / n,
        "rate": rate,
        "env_rate": agents * n / env_s,
        "spread": max(per_step) / min(per_step) - 1.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200, help="timed slots per K = 3 configuration")
    parser.add_argument("--mega-steps", type=int, default=5, help="timed slots for the mega scenario")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--budget-s", type=float, default=8.0, help="time limit of one repeat (a busy machine)"
    )
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--skip-mega", action="store_true")
    parser.add_argument("--batches", default="1,16,64", help="K = 3 batch sizes, comma-separated")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    rows = []
    t0 = time.perf_counter()
    k3 = build_contact_plan(plan_config(compose(["scenario=k3"])))
    print(f"K=3 plan: {k3.n_sats} satellites x {k3.n_slots} slots, built in {time.perf_counter() - t0:.1f} s")
    for batch in (int(b) for b in args.batches.split(",")):
        env = make_env(
            ["scenario=k3", f"env.batch_size={batch}", "env.check_actions=false"], plan=k3, device=args.device
        )
        rows.append(bench(f"k3 B={batch}", env, args.steps, 5, args.repeats, args.budget_s))
        print(f"  {rows[-1]['name']}: {rows[-1]['rate']:,.0f} agent-steps/s")
    if not args.skip_mega:
        t0 = time.perf_counter()
        mega = build_contact_plan(plan_config(compose(["scenario=mega", "time.n_slots=12"])))
        print(
            f"mega plan: {mega.n_sats} satellites x {mega.n_slots} slots (totals scaled to 12 slots), "
            f"built in {time.perf_counter() - t0:.1f} s"
        )
        env = make_env(
            [
                "scenario=mega",
                "time.n_slots=12",
                "env.batch_size=1",
                "env.check_actions=false",
                *scaled_totals(["scenario=mega"], mega.n_slots),
            ],
            plan=mega,
            device=args.device,
        )
        rows.append(bench("mega B=1", env, args.mega_steps, 1, args.repeats, args.budget_s))

    load = os.getloadavg()
    print(
        f"\ncms env, hierarchical structure, {args.threads} intra-op threads, device {args.device}, "
        f"best of {args.repeats}; load average {load[0]:.1f} / {load[1]:.1f} on {os.cpu_count()} cores"
    )
    header = (
        f"{'config':<10} {'B':>3} {'N':>5} {'steps':>5} {'env ms':>8} {'policy ms':>9} {'env %':>6} "
        f"{'agent-steps/s':>14} {'env only':>12} {'spread':>7}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        share = 100 * r["env_ms"] / (r["env_ms"] + r["policy_ms"])
        print(
            f"{r['name']:<10} {r['B']:>3} {r['N']:>5} {r['steps']:>5} "
            f"{r['env_ms']:>8.2f} {r['policy_ms']:>9.2f} "
            f"{share:>5.0f}% {r['rate']:>14,.0f} {r['env_rate']:>12,.0f} {100 * r['spread']:>6.0f}%"
        )
    k3_64 = next((r for r in rows if r["name"] == "k3 B=64"), None)
    if k3_64 is None:
        return
    verdict = "meets" if k3_64["rate"] >= TARGET else "misses"
    print(
        f"\nK=3 B=64: {k3_64['rate']:,.0f} agent-steps/s {verdict} the {TARGET:,} target "
        f"(spread = slowest/fastest repeat - 1; a busy machine shows as a large spread)"
    )


if __name__ == "__main__":
    main()
