"""A job's identity: a digest of everything that decides its result, so that a finished result can stand for
any job of the same identity (hicms.experiment.reuse)."""

from __future__ import annotations

import hashlib
import json
from typing import Any

from omegaconf import OmegaConf

from hicms.config import file_digest, integer_key, without_unchanging
from hicms.version import RESULTS_VERSION

# configuration keys that cannot change a job's result: where it runs and logs, whether it resumes, the
# experiment's own labels (its evaluation seed stride enters through the effective evaluation seed) and the
# upper bound's solver options (``python -m hicms.bound`` alone reads them)
NOT_IDENTITY = (
    *("train.resume", "train.reuse_from", "train.out_dir", "train.progress"),
    *("logger", "experiment", "bound"),
)
# keys that only one action structure reads: for the others they are left out, so that e.g. ICMS under the
# TMS's no-station default has the identity of ICMS under any other TMS reading (the same result)
STRUCTURE_KEYS = {"env.tms_aux_when": "hierarchical"}


def job_identity(cfg: Any) -> str:
    """A digest of everything that decides a job's result: the configuration without ``NOT_IDENTITY`` (and
    without ``IDENTITY_DEFAULTS`` keys at their default, ``STRUCTURE_KEYS`` its structure does not read, or an
    inactive ``faults`` section), the effective evaluation seed and
    ``RESULTS_VERSION``. Two jobs of different sweeps or experiments with the same identity have the same
    result (training and evaluation are deterministic), so one can stand for the other. Interpolations are
    kept as written (their values follow from the rest, and some cannot resolve: a rule-based algorithm has
    no ``algorithm.episodes``), as in a job's saved .hydra/config.yaml."""
    container = OmegaConf.to_container(cfg, resolve=False)
    structure = OmegaConf.select(cfg, "algorithm.action_structure", default=None)
    unread = [key for key, reader in STRUCTURE_KEYS.items() if structure != reader]
    for key in (*NOT_IDENTITY, *unread):
        *parents, last = key.split(".")
        node = container
        for part in parents:
            node = node.get(part, {}) if isinstance(node, dict) else {}
        if isinstance(node, dict):
            node.pop(last, None)
    without_unchanging(container)
    digests = tle_digests(cfg)
    for key in digests:  # a TLE file is its contents, wherever it lies (Walker identities are unchanged)
        container["scenario"]["domains"][key]["constellation"].pop("tle_file")
    container = _canonical(container)
    container["effective_eval_seed"] = effective_eval_seed(cfg)
    if digests:
        container["tle_sha256"] = digests
    container["results_version"] = RESULTS_VERSION
    text = json.dumps(container, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def tle_digests(cfg: Any) -> dict[str, str | None]:
    """Each TLE domain's file by the SHA-256 of its contents (None for a missing file, which the plan names)."""
    out = {}
    for key, domain in (OmegaConf.select(cfg, "scenario.domains", default=None) or {}).items():
        con = domain.get("constellation") or {}
        if con.get("source") == "tle" and con.get("tle_file"):
            out[key] = file_digest(str(con.tle_file))
    return out


def effective_eval_seed(cfg: Any) -> int:
    """The first evaluation draw of a job: ``eval.seed + seed * experiment.eval_seed_stride``, so that each
    training seed is evaluated on its own draws and the algorithms of one seed share them."""
    stride = integer_key(cfg, "experiment.eval_seed_stride", minimum=0)
    return integer_key(cfg, "eval.seed", minimum=0) + integer_key(cfg, "seed", minimum=0) * stride


def _canonical(node: Any) -> Any:
    """A whole float as its integer: ``sgl.fixed_rate_mbps=60`` on a command line and the default ``60.0``
    are one value to the typed configuration (a float key reads both alike), so a sweep point equal to the
    default (the SGL-rate sweep's 60 Mbps, the E_max sweep's 100 kJ, the K = 3 scalability point) is one job.
    Integer keys read a whole float as its integer too (``hicms.config.integer_key`` and the typed sections),
    so ``survival_slots=3.0`` is the job ``3`` in every respect."""
    if isinstance(node, dict):
        return {key: _canonical(value) for key, value in node.items()}
    if isinstance(node, list):
        return [_canonical(value) for value in node]
    if isinstance(node, float) and node.is_integer():
        return int(node)
    return node
