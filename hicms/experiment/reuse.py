"""Finished results and their reuse: a result is finished when its status is ok and its identity the job's; an
archive (``python -m hicms.report --archive``) is indexed by identity once per process."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from hicms.config import hydra_context
from hicms.experiment.identity import job_identity
from hicms.experiment.spec import RESULT_FILE, sweep_jobs
from hicms.version import RESULTS_VERSION


def _identities_of(result_path: Path, record: dict[str, Any], archived: bool = False) -> set[str]:
    """A result's job identities: the one it recorded and, for an archived result (``archived``), the one
    today's rules give its saved .hydra/config.yaml (``IDENTITY_DEFAULTS`` grows as keys are added, so a
    result archived before a key's addition keeps being found).

    Only an archive's config is read: in a job folder that a sweep launches again, Hydra rewrites the config
    before the job decides whether its result stands, so that config may be another run's. An archived
    config is the one archived with its result, and is trusted only when its overrides are the result's and
    it ran under the current ``results_version`` (absent: 1, the only version before it was recorded)."""
    found = {str(record["identity"])} if record.get("identity") else set()
    hydra = result_path.parent / ".hydra"
    if not archived or record.get("results_version", 1) != RESULTS_VERSION:
        return found
    try:
        saved = [str(o) for o in OmegaConf.load(hydra / "overrides.yaml")]
        if saved == [str(o) for o in record.get("overrides", [])]:
            found.add(job_identity(OmegaConf.load(hydra / "config.yaml")))
    except Exception:  # a missing or unreadable config identifies nothing
        pass
    return found


def finished_result(result_path: Path, identity: str, archived: bool = False) -> dict[str, Any] | None:
    """The result at ``result_path`` when it finished (status ok) as a job of ``identity`` (for an archived
    one, under today's rules too: ``_identities_of``), else None."""
    try:
        record = json.loads(result_path.read_text())
    except (OSError, ValueError):  # missing, unreadable, not text or not JSON: no finished result
        return None
    if not isinstance(record, dict) or record.get("status") != "ok":
        return None
    return record if identity in _identities_of(result_path, record, archived) else None


# one index per archive folder and process: a launcher's worker process builds its own
_ARCHIVE_INDEXES: dict[Path, dict[str, Path]] = {}


def _archive_index(folder: Path) -> dict[str, Path]:
    """Identity -> path of every finished result under ``folder`` (the first in path order), read once per
    process: a sweep's jobs all look up the same archive, and identifying a result under today's rules means
    hashing its saved config (about 30 s for the ~900 results under docs/)."""
    if folder in _ARCHIVE_INDEXES:
        return _ARCHIVE_INDEXES[folder]
    index: dict[str, Path] = {}
    for path in sorted(folder.rglob(RESULT_FILE)):
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(record, dict) and record.get("status") == "ok":
            for identity in _identities_of(path, record, archived=True):
                index.setdefault(identity, path)
    _ARCHIVE_INDEXES[folder] = index
    return index


def reusable_result(folder: str | Path, identity: str) -> tuple[dict[str, Any], Path] | None:
    """A finished result of ``identity`` anywhere under ``folder`` (the first in path order), and its path;
    the folder is indexed once per process (an archive does not change during a sweep), and a hit is read
    and checked again."""
    path = _archive_index(Path(folder).resolve()).get(identity)
    record = None if path is None else finished_result(path, identity, archived=True)
    return None if record is None else (record, path)


def pending_jobs(
    archive: str | Path, names: list[str], overrides: list[str] | tuple[str, ...] = ()
) -> dict[str, tuple[int, list[list[str]]]]:
    """For each experiment, its number of jobs and those of them without a finished result of their identity
    under ``archive``: what a sweep with ``train.reuse_from=ARCHIVE`` would still run."""
    from hydra import compose as hydra_compose

    index = _archive_index(Path(archive).resolve())
    plans = {name: sweep_jobs(name, overrides) for name in names}
    out = {}
    with hydra_context():
        for name, jobs in plans.items():
            missing = [
                job
                for job in jobs
                if job_identity(hydra_compose(config_name="config", overrides=job)) not in index
            ]
            out[name] = (len(jobs), missing)
    return out
