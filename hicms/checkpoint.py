"""Checkpoints: atomic writes, and loading that never unpickles arbitrary objects (``weights_only=True``)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch


class CheckpointError(ValueError):
    """A checkpoint that cannot be used: missing, corrupted, or made for another scenario or algorithm."""


def save_checkpoint(payload: dict[str, Any], path: str | Path) -> None:
    """Write ``payload`` to ``path`` through a temporary file and an atomic rename: never a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    torch.save(payload, tmp)
    with open(tmp, "rb") as fh:
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def load_checkpoint(path: str | Path, expected_meta: dict[str, Any] | None = None) -> dict[str, Any]:
    """Load a checkpoint and check that its metadata matches ``expected_meta`` key by key."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint={str(path)!r}: no such file")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for truncated or foreign files
        raise CheckpointError(
            f"checkpoint={str(path)!r}: unreadable or corrupted ({type(err).__name__}: {err})"
        ) from err
    if not isinstance(payload, dict) or "meta" not in payload:
        raise CheckpointError(f"checkpoint={str(path)!r}: not a hicms checkpoint (no 'meta' entry)")
    for key, want in (expected_meta or {}).items():
        got = payload["meta"].get(key)
        if got != want:
            raise CheckpointError(
                f"checkpoint={str(path)!r} was made for {key}={got!r}, but this run has {key}={want!r}"
            )
    return payload
