"""Atomic writes: every output file appears whole or not at all, and a write cut short leaves only a temporary
file that the next run in the same folder removes."""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

TEMP_MARK = ".tmp-"


def temp_path(path: Path) -> Path:
    """The temporary file beside ``path`` that this process writes before the rename."""
    return path.with_name(f".{path.name}{TEMP_MARK}{os.getpid()}")


@contextmanager
def atomic_open(path: str | Path, mode: str = "w", newline: str | None = None) -> Iterator[IO]:
    """Write to a temporary file beside ``path``, flush it to disk and rename it into place once complete
    (``newline`` as for ``open``: ``""`` for the csv module)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path)
    try:
        with open(tmp, mode, newline=newline) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_with(path: str | Path, write: Callable[[IO], Any], mode: str = "wb") -> Path:
    """``write(fh)`` into ``path`` atomically (e.g. ``torch.save`` or ``np.savez``); returns the path."""
    with atomic_open(path, mode) as fh:
        write(fh)
    return Path(path)


def write_text(path: str | Path, text: str) -> Path:
    with atomic_open(path, "w") as fh:
        fh.write(text)
    return Path(path)


def write_json(obj: Any, path: str | Path) -> Path:
    return write_text(path, json.dumps(obj, indent=2))


def remove_stale_temps(folder: str | Path, recursive: bool = False) -> list[Path]:
    """Delete the temporary files that interrupted writes left in ``folder`` (and below it, if
    ``recursive``); returns them."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    found = folder.rglob(".*") if recursive else folder.iterdir()
    stale = [p for p in found if p.name.startswith(".") and TEMP_MARK in p.name and p.is_file()]
    for path in stale:
        path.unlink(missing_ok=True)
    return stale
