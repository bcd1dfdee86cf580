"""Golden digests that pin behaviour across refactors: a change that should not alter any result must leave
them as they are; one that should (a new default, a bumped ``RESULTS_VERSION``) rewrites them on purpose:

    .venv/bin/python tests/test_golden.py --write

- a 216-slot K = 3 rollout of every action structure in both modes under seeded uniform-random feasible
  actions: every slot's observations, masks, rewards and metrics; again under the readings of the results
  archived before the paper's relay credit became the default (``LEGACY_READINGS``), which stay an option;
- the parameters and optimiser state of HICMS after two training rounds (K = 3, 72-slot episodes), to a
  relative 1e-5 (float rounding differs between CPUs);
- the paper experiments' CSV tables of ``python -m hicms.report docs/runs``.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
from pathlib import Path

import pytest
import torch
from tensordict import TensorDictBase

REPO = Path(__file__).resolve().parent.parent
GOLDEN = Path(__file__).with_name("golden.json")
STRUCTURES = {"hierarchical": "hicms", "independent": "idms", "flat": "icms", "direct": "ncms"}
MODES = ("common", "burst")
# the relay credit and TMS reading of the results archived before store_forward and no_station were defaults
LEGACY_READINGS = ("env.relay_credit=unconditional", "env.tms_aux_when=always")


def digest_tensors(items) -> str:
    """sha256 over (name, dtype, shape, bytes) of every tensor, in the given order."""
    h = hashlib.sha256()
    for name, tensor in items:
        tensor = tensor.detach().cpu()
        h.update(f"{name}:{tensor.dtype}:{tuple(tensor.shape)}".encode())
        h.update(tensor.reshape(-1).clone().numpy().tobytes())
    return h.hexdigest()[:24]


def rollout_digest(structure: str, mode: str, plan, readings: tuple[str, ...] = ()) -> str:
    from hicms.algorithms.rules import MaskedRulePolicy
    from hicms.env import make_env

    env = make_env(
        [f"algorithm={STRUCTURES[structure]}", f"mode={mode}", "env.batch_size=2", "seed=7", *readings],
        plan=plan,
    )
    policy = MaskedRulePolicy(env.stages(), "uniform", torch.Generator().manual_seed(11))
    td = env.rollout(plan.n_slots, policy, break_when_any_done=False)
    leaves = td.exclude("_").flatten_keys(".")
    assert isinstance(leaves, TensorDictBase)
    return digest_tensors(sorted(leaves.items()))


def training_summary(tmp: Path) -> dict[str, list[float]]:
    """Each parameter and optimiser-state tensor by its sum and its sum of squares (float64). Training's float
    arithmetic rounds differently on CPUs with other vector units (AVX-512 or not), so training is pinned to a
    relative 1e-5 (``TRAINING_RTOL``) rather than bit for bit; the rollouts are pinned bit for bit."""
    from hicms.config import compose
    from hicms.experiment.train import train

    cfg = compose(
        [
            "scenario=k3",
            "time.n_slots=72",
            "train.envs=2",
            "train.episodes=4",
            "train.progress=false",
            "eval.episodes=1",
            f"train.out_dir={tmp}",
        ]
    )
    train(cfg)
    payload = torch.load(tmp / "checkpoint.pt", weights_only=True)
    state = sorted(payload["model"].items())
    optim = []
    for stage, opts in sorted(payload["optimizer"].items()):
        for part, opt in sorted(opts.items()):
            for index, values in sorted(opt["state"].items()):
                optim += [
                    (f"{stage}.{part}.{index}.{k}", v) for k, v in sorted(values.items()) if k != "step"
                ]
    return {name: [float(t.double().sum()), float(t.double().square().sum())] for name, t in state + optim}


def report_digest(tmp: Path) -> str:
    """The paper experiments' tables (the archive also holds studies beyond the paper, which grow)."""
    from hicms.paper_results import PAPER_EXPERIMENTS
    from hicms.report import make_report

    make_report(REPO / "docs" / "runs", tmp)
    h = hashlib.sha256()
    for path in sorted(p for p in tmp.glob("*.csv") if p.stem.startswith(tuple(PAPER_EXPERIMENTS))):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:24]


def k3_plan():
    from hicms.config import compose, plan_config
    from hicms.network.contact_plan import build_contact_plan

    return build_contact_plan(plan_config(compose(["scenario=k3"])))


def current(tmp: Path) -> dict:
    plan = k3_plan()
    out = {f"rollout/{s}/{m}": rollout_digest(s, m, plan) for s in STRUCTURES for m in MODES}
    out |= {
        f"rollout_legacy/{s}/{m}": rollout_digest(s, m, plan, LEGACY_READINGS)
        for s in STRUCTURES
        for m in MODES
    }
    out["training/hicms"] = training_summary(tmp / "train")
    out["report/docs_runs"] = report_digest(tmp / "report")
    return out


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text())


@pytest.fixture(scope="module")
def plan():
    return k3_plan()


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("structure", STRUCTURES)
def test_rollouts_match_their_golden_digest(golden, plan, structure, mode):
    assert rollout_digest(structure, mode, plan) == golden[f"rollout/{structure}/{mode}"]


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("structure", STRUCTURES)
def test_legacy_reading_rollouts_match_their_golden_digest(golden, plan, structure, mode):
    got = rollout_digest(structure, mode, plan, LEGACY_READINGS)
    assert got == golden[f"rollout_legacy/{structure}/{mode}"]


TRAINING_RTOL = 1e-5


def test_two_training_rounds_match_their_golden_summary(golden, tmp_path):
    got, want = training_summary(tmp_path), golden["training/hicms"]
    assert sorted(got) == sorted(want)
    off = {
        name: (got[name], want[name])
        for name in want
        if not all(
            math.isclose(a, b, rel_tol=TRAINING_RTOL, abs_tol=0.0)
            for a, b in zip(got[name], want[name], strict=True)
        )
    }
    assert off == {}


def test_the_archive_report_matches_its_golden_digest(golden, tmp_path):
    assert report_digest(tmp_path) == golden["report/docs_runs"]


if __name__ == "__main__":
    import tempfile

    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/test_golden.py --write")
    with tempfile.TemporaryDirectory() as tmp:
        GOLDEN.write_text(json.dumps(current(Path(tmp)), indent=2, sort_keys=True) + "\n")
    print(f"wrote {GOLDEN}")
