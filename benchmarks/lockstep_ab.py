"""A/B of the env step between an older commit and the working tree, in one process, slot by slot.

The machine's speed drifts by up to 2x within an hour (docs/performance.md), so two benchmark runs minutes
apart do not compare versions. Here both versions run in the same process: the old commit's ``hicms`` and
``conf`` are extracted (``git archive``) under the package name ``hicms_old``, each version gets its own env
of the same scenario and batch size, and every slot one of the two, drawn at random, takes its step. Both
see the same machine at the same moments; the ratio of their mean slot times is the speed-up.

    python benchmarks/lockstep_ab.py OLD_COMMIT [--batches 1,16,64] [--episodes 2] [--threads 2] [--mega]

``--mega``: the mega scenario at B = 1 instead (12-slot plan, mission totals scaled to it, as ``bench_env``).
"""

from __future__ import annotations

import argparse
import importlib
import io
import random
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import torch
from bench_env import masked_uniform_policy, scaled_totals

ROOT = Path(__file__).resolve().parent.parent
WARMUP = 5  # slots per episode left out of the timing (1 for the 12-slot mega plan)
MEGA = ["scenario=mega", "time.n_slots=12", "env.batch_size=1", "env.check_actions=false"]


def extract(commit: str, into: Path) -> None:
    """``hicms`` and ``conf`` of ``commit`` under ``into`` (``git archive``); a named exit where the commit is
    not in this clone's history."""
    done = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", commit, "hicms", "conf"], capture_output=True
    )
    if done.returncode != 0:  # a shallow clone, or a commit of another repository
        sys.exit(f"commit {commit!r} is not in {ROOT}'s history: {done.stderr.decode().strip()}")
    with tarfile.open(fileobj=io.BytesIO(done.stdout)) as tar:
        tar.extractall(into, filter="data")


def extract_old(commit: str, into: Path) -> None:
    """``extract``, the package renamed ``hicms_old`` (so that both versions import in one process)."""
    extract(commit, into)
    (into / "hicms").rename(into / "hicms_old")
    pattern = re.compile(r"\b(from|import) hicms(?=[. \n])")
    for path in (into / "hicms_old").rglob("*.py"):
        path.write_text(pattern.sub(r"\1 hicms_old", path.read_text()))


def make_env(package: str, batch: int | None):
    """K = 3 at ``batch``, or the mega scenario (``batch`` None), from ``package``'s own code."""
    config = importlib.import_module(f"{package}.config")
    env_module = importlib.import_module(f"{package}.env")
    plans = importlib.import_module(f"{package}.network.contact_plan")
    overrides = (
        MEGA if batch is None else ["scenario=k3", f"env.batch_size={batch}", "env.check_actions=false"]
    )
    plan = plans.build_contact_plan(
        config.plan_config(config.compose(overrides[:2] if batch is None else ["scenario=k3"]))
    )
    totals = scaled_totals(overrides[:1], plan.n_slots) if batch is None else []
    return env_module.make_env(overrides + totals, plan=plan)


def lockstep(envs: dict, episodes: int, warmup: int, seed: int = 0) -> dict[str, tuple[float, float, int]]:
    """(policy seconds, env seconds, timed slots) per version, the slots interleaved at random."""
    rng = random.Random(seed)
    policies = {name: masked_uniform_policy(env) for name, env in envs.items()}
    totals = {name: [0.0, 0.0, 0] for name in envs}
    for _ in range(episodes):
        tds = {name: env.reset() for name, env in envs.items()}
        slots = {name: 0 for name in envs}
        n_slots = {name: env.plan.n_slots for name, env in envs.items()}
        while any(slots[name] < n_slots[name] for name in envs):
            name = rng.choice([n for n in envs if slots[n] < n_slots[n]])
            t0 = time.perf_counter()
            td = policies[name](tds[name])
            t1 = time.perf_counter()
            tds[name] = envs[name].step(td)["next"]
            t2 = time.perf_counter()
            if slots[name] >= warmup:
                totals[name][0] += t1 - t0
                totals[name][1] += t2 - t1
                totals[name][2] += 1
            slots[name] += 1
    return {name: tuple(v) for name, v in totals.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commit", help="the older commit (anything git accepts)")
    parser.add_argument("--batches", default="1,16,64")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--mega", action="store_true", help="the mega scenario at B = 1 instead of K = 3")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as tmp:
        extract_old(args.commit, Path(tmp))
        sys.path.insert(0, tmp)
        name = "mega (12-slot plan)" if args.mega else "K = 3"
        print(
            f"{name}, {args.episodes} episodes per version, slots interleaved at random, {args.threads} threads"
        )
        print(
            f"{'B':>3} {'old ms':>8} {'new ms':>8} {'old agent-steps/s':>18} {'new agent-steps/s':>18} "
            f"{'new env alone':>14} {'speed-up':>9}"
        )
        for batch in [None] if args.mega else [int(b) for b in args.batches.split(",")]:
            envs = {"old": make_env("hicms_old", batch), "new": make_env("hicms", batch)}
            result = lockstep(envs, args.episodes, 1 if args.mega else WARMUP)
            batch = envs["new"].batch_size[0]
            agents = batch * envs["new"].plan.n_sats
            per_slot = {name: (p + e) / n for name, (p, e, n) in result.items()}
            p, e, n = result["new"]
            print(
                f"{batch:>3} {1e3 * per_slot['old']:>8.2f} {1e3 * per_slot['new']:>8.2f} "
                f"{agents / per_slot['old']:>18,.0f} {agents / per_slot['new']:>18,.0f} "
                f"{agents * n / e:>14,.0f} {per_slot['old'] / per_slot['new']:>8.3f}x"
            )


if __name__ == "__main__":
    main()
