"""Checkpoints: atomic writes, loading that never unpickles arbitrary objects (``weights_only=True``), and the
identity of the run that made each one, so that no run resumes, and no evaluation presents, another run's
training.

A checkpoint records ``run_identity(cfg)``: the flattened configuration that decides what a training produces
(everything but where it runs, logs and is evaluated, and how long it trains: a resumed run may train further),
the digest of every input file the scenario reads, and ``RESULTS_VERSION``. Resume refuses any difference;
evaluation compares what defines the policy (``POLICY_KEYS``) and accepts another value only in the sections
that ``eval.allow_changed`` names (cross-evaluation), recording each change in its result.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from hicms.atomic import write_with
from hicms.errors import HicmsError
from hicms.version import RESULTS_VERSION


class CheckpointError(HicmsError):
    """A checkpoint that cannot be used: missing, corrupted, or made by another run."""


# keys that cannot change what a training produces
NOT_TRAINING = (
    *("eval", "checkpoint", "export", "bound", "experiment", "logger", "device", "torch_threads"),
    *("train.resume", "train.reuse_from", "train.out_dir", "train.progress", "train.checkpoint_every"),
    *("train.episodes", "algorithm.episodes"),
)
# what an evaluation must share with the checkpoint's training: the agents, observations, actions and networks
# of the policy, its training seed (the result is labelled with it), and the conditions it was trained under
POLICY_KEYS = (
    *(
        "seed",
        "scenario",
        "ground",
        "time",
        "geometry",
        "links",
        "sgl",
        "missions",
        "mode",
        "resources",
        "faults",
        "env",
    ),
    *("algorithm.name", "algorithm.action_structure", "algorithm.branch_width", "algorithm.hidden_width"),
    *("algorithm.share_params", "code"),
)
# what an evaluation may be told (``eval.allow_changed``) to accept other values of: the conditions the policy
# meets, never what defines its agents, observations or actions
CHANGEABLE_FOR_EVALUATION = (
    *("mode", "missions", "resources", "faults", "sgl", "links", "geometry", "ground", "time"),
)
DIGEST = ":sha256"  # an input file's key in an identity: its contents' digest, not its path
# input files whose contents decide the scenario: (config path pattern, key of the file name)
_FILE_KEYS = ("tle_file", "stations_file")


def flatten(node: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings as dotted keys (lists stay values)."""
    if not isinstance(node, dict):
        return {prefix: node}
    out: dict[str, Any] = {}
    for key, value in node.items():
        out.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    return out


def run_identity(cfg: Any) -> dict[str, Any]:
    """What decides a training's result, as dotted keys: the resolved configuration less ``NOT_TRAINING``, each
    input file by the sha256 of its contents (``<key>:sha256``, so a byte-identical copy elsewhere is the same
    input) and the code's results version (``code.results_version``)."""
    from hicms.config import file_digest

    flat = flatten(OmegaConf.to_container(cfg, resolve=True))
    flat = {k: v for k, v in flat.items() if not _under(k, NOT_TRAINING)}
    for key, value in list(flat.items()):
        if key.rsplit(".", 1)[-1] in _FILE_KEYS and isinstance(value, str):
            del flat[key]
            flat[key + DIGEST] = file_digest(value)
    flat["code.results_version"] = RESULTS_VERSION
    return flat


def _under(key: str, prefixes: tuple[str, ...]) -> bool:
    return any(key == p or key.startswith(p + ".") for p in prefixes)


def comparable(flat: dict[str, Any]) -> dict[str, Any]:
    """An identity without what an older checkpoint could not record and that changes nothing
    (``hicms.config.without_unchanging``)."""
    from hicms.config import without_unchanging

    nested: dict[str, Any] = {}
    for key, value in flat.items():
        *parents, last = key.split(".")
        node = nested
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    return flatten(without_unchanging(nested))


def differences(recorded: dict[str, Any], current: dict[str, Any], keys: tuple[str, ...] | None = None):
    """``(key, recorded value, current value)`` for every key in which two identities differ (within ``keys``
    when given), compared as ``comparable``; the values are those recorded, ``<absent>`` where a side has no
    such key."""
    absent = "<absent>"
    left, right = comparable(recorded), comparable(current)
    names = sorted(set(left) | set(right))
    if keys is not None:
        names = [n for n in names if _under(n, keys)]
    return [
        (n, recorded.get(n, absent), current.get(n, absent))
        for n in names
        if left.get(n, absent) != right.get(n, absent)
    ]


def describe(diffs: list[tuple[str, Any, Any]]) -> str:
    key, was, now = diffs[0]
    more = f" (and {len(diffs) - 1} more: {', '.join(d[0] for d in diffs[1:4])})" if len(diffs) > 1 else ""
    if key.endswith(DIGEST):
        file = key.removesuffix(DIGEST)
        return f"another {file}: its contents differ (sha256 {str(was)[:12]}... there, {str(now)[:12]}... here){more}"
    return f"{key}={was!r} there, {key}={now!r} here{more}"


def save_checkpoint(payload: dict[str, Any], path: str | Path) -> None:
    """Write ``payload`` atomically: never a half-written file."""
    write_with(path, lambda fh: torch.save(payload, fh))


def require_checkpoint_file(path: str | Path) -> Path:
    """``path`` as a file to load, or a named error (a run folder given for its checkpoint says so)."""
    path = Path(path)
    if path.is_dir():
        raise CheckpointError(
            f"checkpoint={str(path)!r}: a folder, not a checkpoint file (a run folder's is "
            f"{str(path / 'checkpoint.pt')!r})"
        )
    if not path.is_file():
        raise CheckpointError(f"checkpoint={str(path)!r}: no such file")
    return path


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """A hicms checkpoint's payload, or a named error for a missing, foreign or corrupted file."""
    path = require_checkpoint_file(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for truncated or foreign files
        raise CheckpointError(
            f"checkpoint={str(path)!r}: unreadable or corrupted, not a complete torch checkpoint "
            f"({type(err).__name__})"
        ) from err
    if not isinstance(payload, dict) or "meta" not in payload:
        raise CheckpointError(f"checkpoint={str(path)!r}: not a hicms checkpoint (no 'meta' entry)")
    if "identity" not in payload["meta"]:
        raise CheckpointError(
            f"checkpoint={str(path)!r}: written by an older hicms that did not record its run's identity; "
            "train it again (or move it aside)"
        )
    return payload


def check_resume(payload: dict[str, Any], identity: dict[str, Any], path: str | Path) -> None:
    """A run resumes only its own checkpoint: every key of the identity agrees."""
    diffs = differences(payload["meta"]["identity"], identity)
    if diffs:
        raise CheckpointError(
            f"train.resume: {str(path)!r} holds another run's checkpoint: {describe(diffs)}; resume with the "
            "same configuration, or train into another folder (train.out_dir)"
        )


def check_evaluation(
    payload: dict[str, Any], identity: dict[str, Any], path: str | Path, allow_changed: list[str]
) -> dict[str, list[Any]]:
    """An evaluation of a checkpoint shares its policy's definition (``POLICY_KEYS``); other values of the
    sections in ``allow_changed`` are accepted and returned as ``{key: [trained, evaluated]}``."""
    diffs = differences(payload["meta"]["identity"], identity, POLICY_KEYS)
    refused = [d for d in diffs if not _under(d[0], tuple(allow_changed))]
    if refused:
        hint = (
            f"; to cross-evaluate under other {refused[0][0].split('.')[0]} settings, add "
            f"eval.allow_changed=[{refused[0][0].split('.')[0]}]"
            if _under(refused[0][0], CHANGEABLE_FOR_EVALUATION)
            else ""
        )
        raise CheckpointError(f"checkpoint={str(path)!r} was trained with {describe(refused)}{hint}")
    return {key: [was, now] for key, was, now in diffs}
