"""Constellation scale (``make bench``): contact-plan build and one episode of random feasible actions at about
5,000, 14,500 and 40,000 satellites, with each build's peak memory.

Each scale runs in a fresh child process, so that its peak resident memory is its own: the plan's build (the
whole 216-slot plan, every sub-slot sunlight sample), then the env on that plan (B = 1, the hierarchical
structure, ``env.check_actions=false`` as in training) and one whole episode under the masked-uniform policy
of ``bench_env.py``. Targets at 40,000 satellites: the plan in <= 60 s with <= 8 GiB peak, the episode in
<= 60 s. Time the scales on an otherwise idle machine (``kill -STOP`` other jobs): a busy core slows torch's
two threads several times.

    python benchmarks/bench_scale.py [--scales mega,mega14k,gen2] [--slots 216] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_env import masked_uniform_policy  # noqa: E402

from hicms.config import compose, plan_config  # noqa: E402
from hicms.env import make_env  # noqa: E402
from hicms.network.contact_plan import build_contact_plan  # noqa: E402

# scale name -> the scenario's overrides
SCALES = {
    "mega": ["scenario=mega"],  # 5,046 satellites of nine systems
    "mega14k": [  # 14,550: the mega scenario with Starlink's first two shells at 288 planes
        "scenario=mega",
        "scenario.domains.STARLINK_S1.constellation.planes=288",
        "scenario.domains.STARLINK_S2.constellation.planes=288",
    ],
    "gen2": ["scenario=gen2"],  # 39,596: Starlink Gen2, Kuiper and OneWeb Gen2 as filed
}
TARGET_PLAN_S, TARGET_PEAK_GIB, TARGET_EPISODE_S = 60.0, 8.0, 60.0


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # Linux reports KiB


def child(scale: str, slots: int, threads: int) -> dict:
    """One scale in this (fresh) process: plan, env and episode times, peak memory after the plan and at the end."""
    torch.set_num_threads(threads)
    overrides = [*SCALES[scale], f"time.n_slots={slots}"]
    build_contact_plan(plan_config(compose(["scenario=k2", "time.n_slots=2"])))  # warm up torch's kernels
    before = peak_mib()
    start = time.perf_counter()
    plan = build_contact_plan(plan_config(compose(overrides)))
    plan_s = time.perf_counter() - start
    plan_peak = peak_mib()
    start = time.perf_counter()
    env = make_env([*overrides, "env.batch_size=1", "env.check_actions=false"], plan=plan)
    policy = masked_uniform_policy(env)
    td = env.reset()
    env_s = time.perf_counter() - start
    start = time.perf_counter()
    for _ in range(plan.n_slots):
        td = env.step(policy(td))["next"]
    episode_s = time.perf_counter() - start
    done = bool(td["done"].all())
    return {
        "scale": scale,
        "n_sats": plan.n_sats,
        "n_links": int(plan.topology.edges.shape[0]),
        "n_slots": plan.n_slots,
        "plan_s": plan_s,
        "plan_peak_mib": plan_peak,
        "before_mib": before,
        "env_s": env_s,
        "episode_s": episode_s,
        "episode_done": done,
        "peak_mib": peak_mib(),
        "threads": threads,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scales", default=",".join(SCALES), help=f"comma-separated, of {', '.join(SCALES)}")
    parser.add_argument("--slots", type=int, default=216)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(child(args.child, args.slots, args.threads)))
        return
    scales = args.scales.split(",")
    unknown = [s for s in scales if s not in SCALES]
    if unknown:
        parser.error(f"--scales={unknown[0]!r}: not a scale; allowed: {', '.join(SCALES)}")
    rows = []
    for scale in scales:
        run = subprocess.run(
            [
                sys.executable,
                __file__,
                "--child",
                scale,
                f"--slots={args.slots}",
                f"--threads={args.threads}",
            ],
            capture_output=True,
            text=True,
        )
        if run.returncode:
            sys.exit(f"bench_scale: the {scale} child failed:\n{run.stderr[-2000:]}")
        rows.append(json.loads(run.stdout.strip().splitlines()[-1]))
    load = os.getloadavg()
    print(
        f"constellation scale: {args.slots}-slot plans, {args.threads} intra-op threads; load average "
        f"{load[0]:.1f} / {load[1]:.1f} on {os.cpu_count()} cores"
    )
    print(
        f"{'scale':<8} {'sats':>7} {'links':>7} {'plan s':>7} {'plan peak GiB':>13} {'env set-up s':>12} "
        f"{'episode s':>9} {'peak GiB':>8}"
    )
    for r in rows:
        print(
            f"{r['scale']:<8} {r['n_sats']:>7,} {r['n_links']:>7,} {r['plan_s']:>7.1f} "
            f"{r['plan_peak_mib'] / 1024:>13.2f} {r['env_s']:>12.1f} {r['episode_s']:>9.1f} "
            f"{r['peak_mib'] / 1024:>8.2f}" + ("" if r["episode_done"] else "  (episode not done)")
        )
    largest = max(rows, key=lambda r: r["n_sats"])
    if largest["n_sats"] >= 39_000 and args.slots == 216:
        met = (
            largest["plan_s"] <= TARGET_PLAN_S
            and largest["plan_peak_mib"] / 1024 <= TARGET_PEAK_GIB
            and largest["episode_s"] <= TARGET_EPISODE_S
        )
        print(
            f"targets at {largest['n_sats']:,} satellites: plan <= {TARGET_PLAN_S:g} s with <= "
            f"{TARGET_PEAK_GIB:g} GiB peak, episode <= {TARGET_EPISODE_S:g} s: {'met' if met else 'MISSED'}"
        )


if __name__ == "__main__":
    main()
