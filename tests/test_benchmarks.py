"""The benchmark scripts of ``make bench`` run against the current code, at their smallest settings.

They are not timed here (timings belong to ``make bench`` on a quiet machine); these runs only keep them from
falling behind the package's interfaces, which they once did unnoticed. The A/B scripts compare the
checkout's own commit with the working tree (the same code in a clean checkout), whose trainings must be
bit-identical.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def bench(script: str, *args: str) -> str:
    """The script's standard output; a failure shows its standard error."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "WANDB_MODE": "offline"},
        timeout=900,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def head_commit() -> str:
    done = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip("not a git checkout: the A/B scripts compare a commit with the working tree")
    return done.stdout.strip()


def test_the_training_profile_names_every_part():
    out = bench("train_profile.py", "--slots", "6", "--windows", "1")
    for part in ("policy networks (3 stages)", "env step", "step_mdp", "learner update (per window)"):
        assert part in out
    assert "three seeds as one batch" in out


def test_the_training_ab_trains_both_versions_alike():
    out = bench("train_ab.py", head_commit(), "--episodes", "1", "--envs", "1", "--pairs", "1")
    assert "MCR histories identical" in out
    assert "training MCR per episode bit-identical to the old commit's" in out


def test_the_lockstep_ab_steps_both_versions():
    out = bench("lockstep_ab.py", head_commit(), "--batches", "1", "--episodes", "1", "--threads", "1")
    assert re.search(r"^\s+1\s+[\d.]+\s+[\d.]+\s+[\d,]+\s+[\d,]+\s+[\d,]+\s+[\d.]+x$", out, re.M), out


def test_the_env_and_scale_benchmarks_run():
    out = bench("bench_env.py", "--steps", "3", "--repeats", "1", "--skip-mega", "--batches", "1")
    assert re.search(r"^k3 B=1\s+1\s+138\s+3\s", out, re.M), out
    out = bench("bench_scale.py", "--scales", "mega", "--slots", "3", "--threads", "1")
    assert re.search(r"^mega\s+5,046\s", out, re.M), out
