"""Training throughput A/B (``make bench``): HICMS training episodes per second at K = 3 (Mode 1), an older
commit against the working tree, alternately on the same machine.

The machine's speed drifts by up to 2x within an hour, so two benchmark runs minutes apart do not compare
versions. Here the two versions train in turn, ``--pairs`` times, in alternating order (old first, then new
first, ...): each a fresh process (``python -m hicms.train``, the old commit's ``hicms`` and ``conf`` extracted
by ``git archive`` and put first on its ``PYTHONPATH``) training ``--episodes`` episodes of the same seed with
the same settings (each under the readings from before the newer keys existed, ``earlier_readings``, so that
both train the same algorithm). A training's own clock (``train_s`` of its
``train_summary.json``: collection and updates, without start-up and the final evaluation) is the
measurement; the ratio of the two versions' median
episodes per second is the speed-up. Each pair's training MCR histories are compared as well: "identical"
means every episode's MCR agrees to the last bit.

    python benchmarks/train_ab.py OLD_COMMIT [--episodes 8] [--pairs 3] [--threads 1] [--envs 4]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from lockstep_ab import extract

from hicms.version import IDENTITY_DEFAULTS

ROOT = Path(__file__).resolve().parent.parent


def earlier_readings(code: Path) -> list[str]:
    """Overrides that give ``code`` the env's and the learner's behaviour from before their newer keys
    existed (``IDENTITY_DEFAULTS``), for the keys its configuration has (an older commit may lack them: it
    then behaves so already); both versions so train the same algorithm."""
    sections = ("env", "algorithm", "mode")
    wanted = {k: v for k, v in IDENTITY_DEFAULTS.items() if k.split(".")[0] in sections}
    probe = (
        "import json, sys; from omegaconf import OmegaConf; from hicms.config import compose; "
        "cfg = compose(['scenario=k3', 'mode=common']); "
        "print(json.dumps([k for k in sys.argv[1:] if OmegaConf.select(cfg, k, default='<absent>') != '<absent>']))"
    )
    env = {**os.environ, "PYTHONPATH": str(code)}
    done = subprocess.run(
        [sys.executable, "-c", probe, *wanted], cwd=code, env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        sys.exit(f"train_ab: could not compose the configuration of {code}:\n{done.stderr[-2000:]}")
    return [f"{key}={json.dumps(wanted[key])}" for key in json.loads(done.stdout)]


def train_once(code: Path, out: Path, args: argparse.Namespace, extra: list[str]) -> dict:
    """One training of ``code`` into ``out`` (``extra``: overrides for this version): its
    train_summary.json."""
    overrides = [
        *extra,
        "scenario=k3",
        "mode=common",
        "seed=0",
        f"train.episodes={args.episodes}",
        f"train.envs={args.envs}",
        f"torch_threads={args.threads}",
        f"device={args.device}",
        "train.progress=false",
        "logger=csv",
        "eval.episodes=1",
        f"train.out_dir={out}",
        f"hydra.run.dir={out}/hydra",
    ]
    env = {**os.environ, "PYTHONPATH": str(code), "WANDB_MODE": "offline"}
    done = subprocess.run(
        [sys.executable, "-m", "hicms.train", *overrides], cwd=code, env=env, capture_output=True, text=True
    )
    if done.returncode != 0:
        sys.exit(f"train_ab: the training of {code} failed:\n{done.stderr[-2000:]}")
    return json.loads((out / "train_summary.json").read_text())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commit", help="the older commit (anything git accepts)")
    parser.add_argument("--episodes", type=int, default=8, help="training episodes per training")
    parser.add_argument("--pairs", type=int, default=3, help="trainings per version, alternating")
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads (torch_threads)")
    parser.add_argument("--envs", type=int, default=4, help="train.envs (a multiple of it is trained)")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        extract(args.commit, old)
        codes = {"old": old, "new": ROOT}
        readings = {name: earlier_readings(code) for name, code in codes.items()}
        rates: dict[str, list[float]] = {"old": [], "new": []}
        identical = True
        print(
            f"HICMS training, K = 3, Mode 1, {args.episodes} episodes per training (train.envs={args.envs}), "
            f"{args.threads} thread(s), {args.device}; old = {args.commit}, new = the working tree"
        )
        for pair in range(args.pairs):
            order = ["old", "new"] if pair % 2 == 0 else ["new", "old"]
            histories = {}
            for name in order:
                summary = train_once(codes[name], Path(tmp) / f"{name}{pair}", args, readings[name])
                rates[name].append(summary["episodes"] / summary["train_s"])
                histories[name] = [h["mcr"] for h in summary["history"]]
            same = histories["old"] == histories["new"]
            identical &= same
            print(
                f"pair {pair + 1}: old {rates['old'][-1]:.3f} ep/s, new {rates['new'][-1]:.3f} ep/s, "
                f"ratio {rates['new'][-1] / rates['old'][-1]:.2f}x, MCR histories "
                f"{'identical' if same else 'DIFFER'}"
            )
        old_rate, new_rate = (statistics.median(rates[n]) for n in ("old", "new"))
        print(
            f"median: old {old_rate:.3f} ep/s ({1 / old_rate:.2f} s/episode), new {new_rate:.3f} ep/s "
            f"({1 / new_rate:.2f} s/episode): speed-up {new_rate / old_rate:.2f}x; training MCR per episode "
            f"{'bit-identical' if identical else 'NOT identical'} to the old commit's"
        )


if __name__ == "__main__":
    main()
