"""Archiving runs to commit (only what a report needs) and counting what a sweep would still run against an
archive."""

from __future__ import annotations

import filecmp
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from hicms.atomic import write_with
from hicms.config import ConfigError
from hicms.experiment import (
    BOUND_FILE,
    RESULT_FILE,
    pending_jobs,
)
from hicms.report.jobs import (
    DEFAULT_ALGORITHM,
    NOT_JOB,
    OK,
    find_files,
    gather,
    override_key,
    override_value,
    planned_jobs,
    read_yaml,
    runs_root,
)


def archive_runs(runs_dir: str | Path, dest: str | Path) -> int:
    """Copy what a report needs from every sweep under ``runs_dir`` into ``dest``, in the same layout
    (linked sweeps become folders): each sweep's multirun.yaml and each job's result.json (or a bound run's
    bound.json) and .hydra overrides and config, a few hundred kB per sweep, small enough to commit. The
    report of the archive is the report of the runs, and a job of the same configuration run with
    ``train.reuse_from=DEST`` takes its result (``hicms.experiment.run_point``). Returns the number of files
    copied.

    A file already in ``dest`` is replaced only by one of the same job or sweep (``_archived_as``), as when
    a sweep is archived again once more of its jobs finished. Sweeps of another machine laid out alike (job
    folders 0, 1, ... of other seeds) would replace other jobs' results: that is refused before anything is
    copied, naming the files, so each machine's sweeps go into a folder of their own under one archive."""
    root = runs_root(runs_dir)
    files = find_files(root, RESULT_FILE, BOUND_FILE, "multirun.yaml", "overrides.yaml", "config.yaml")
    chosen = (
        files[RESULT_FILE]
        + files[BOUND_FILE]
        + files["multirun.yaml"]
        + [p for name in ("overrides.yaml", "config.yaml") for p in files[name] if p.parent.name == ".hydra"]
    )
    copies = [(path, Path(dest) / path.relative_to(root)) for path in chosen]
    # a job that took its result from this very archive (``train.reuse_from``) leaves the archived original
    # and its config as they are: a copy would claim to be reused from itself
    own = {
        path.parent
        for path, target in copies
        if path.name == RESULT_FILE and _reused_from(path) == target.resolve()
    }
    copies = [
        (p, t) for p, t in copies if (p.parent.parent if p.parent.name == ".hydra" else p.parent) not in own
    ]
    taken = [
        target
        for path, target in copies
        if target.is_file()
        and not filecmp.cmp(path, target, shallow=False)
        and _archived_as(target) != _archived_as(path)
    ]
    if taken:
        raise ConfigError(
            f"--archive={str(dest)!r}: the runs of {runs_dir} would replace files of other jobs or sweeps "
            f"there ({len(taken)}, e.g. {taken[0]}); nothing was copied: archive the sweeps of each "
            f"machine (or part of a sweep) into a folder of their own, such as {Path(dest) / 'MACHINE'}"
        )
    for path, target in copies:  # each file whole or not at all: an interrupted archive leaves no torn file
        target.parent.mkdir(parents=True, exist_ok=True)
        write_with(target, lambda fh, source=path: fh.write(source.read_bytes()))
    return len(copies)


def _reused_from(result: Path) -> Path | None:
    try:
        source = json.loads(result.read_text()).get("reused_from")
    except (OSError, ValueError, AttributeError):
        return None
    return Path(source).resolve() if source else None


def _archived_as(path: Path) -> Any:
    """What an archived file stands for: a sweep's multirun.yaml for the jobs it plans, a job's result.json
    and .hydra files for the job, each job as its overrides without those that cannot change its result
    (``NOT_JOB``): the same job whatever archive it is reused from, or where it ran."""
    if path.name == "multirun.yaml":
        planned = planned_jobs(read_yaml(path) or {})
        return frozenset(map(_job_of, planned)) if planned else path.read_bytes()
    job_dir = path.parent.parent if path.parent.name == ".hydra" else path.parent
    try:
        if (job_dir / ".hydra" / "overrides.yaml").is_file():
            overrides = OmegaConf.load(job_dir / ".hydra" / "overrides.yaml")
        else:
            overrides = json.loads((job_dir / RESULT_FILE).read_text()).get("overrides", [])
    except Exception:  # a damaged file stands for nothing but its own bytes
        return path.read_bytes()
    return _job_of([str(o) for o in overrides])


def _job_of(overrides: list[str] | tuple[str, ...]) -> frozenset[str]:
    return frozenset(o for o in overrides if not NOT_JOB.match(override_key(o)))


def _job_label(job: tuple[str, ...]) -> str:
    """A job's algorithm as its overrides name it; else its variant (which sets the algorithm where it is not
    the default); else the default algorithm."""
    for key in ("algorithm", "variant"):
        value = override_value(job, key)
        if value is not None:
            return value if key == "algorithm" else f"+variant={value}"
    return DEFAULT_ALGORITHM


def pending_table(runs_dir: str | Path, names: list[str], overrides: list[str]) -> str:
    """A markdown table of what a sweep with ``train.reuse_from=RUNS_DIR`` would still run, per experiment and
    algorithm: what is left of ``make reproduce`` against an archive."""
    root = runs_root(runs_dir)
    lines = [
        f"Jobs without a finished result under {runs_dir} (overrides: {' '.join(overrides) or 'none'}):",
        "",
        "| experiment | jobs | finished | to run | to run, by algorithm or variant |",
        "|---|---|---|---|---|",
    ]
    total = left = 0
    for name, (count, missing) in pending_jobs(root, names, overrides).items():
        algorithms: dict[str, int] = defaultdict(int)
        for job in missing:
            algorithms[_job_label(job)] += 1
        by_algorithm = ", ".join(f"{a} {n}" for a, n in sorted(algorithms.items()))
        lines.append(f"| {name} | {count} | {count - len(missing)} | {len(missing)} | {by_algorithm} |")
        total, left = total + count, left + len(missing)
    lines.append(f"| all | {total} | {total - left} | {left} | |")
    return "\n".join(lines)


MANIFEST = "MANIFEST.md"


def manifest(runs_dir: str | Path) -> str:
    """The provenance of every sweep folder under ``runs_dir``: its experiment, the command line it was
    launched with, how many of its jobs finished (and how many of those took an archived result), and the
    commits of the code that ran them."""
    root = runs_root(runs_dir)
    by_sweep: dict[str, list] = defaultdict(list)
    for job in gather(root):
        by_sweep[job.sweep].append(job)
    lines = [
        f"# Provenance of {root.name}",
        "",
        "Written by `python -m hicms.report RUNS_DIR --manifest` from the sweeps' `multirun.yaml` and each "
        "job's `result.json`.",
        "",
        "| sweep folder | experiment | launched with | jobs | finished | reused | other | code (jobs) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for sweep in sorted(by_sweep):
        jobs = by_sweep[sweep]
        multirun = root.parent / sweep / "multirun.yaml"
        record = (read_yaml(multirun) if multirun.is_file() else None) or {}
        task = ((record.get("hydra") or {}).get("overrides") or {}).get("task") or []
        finished = [j for j in jobs if j.status == OK]
        reused = sum(1 for j in finished if (j.result or {}).get("reused_from"))
        codes: dict[str, int] = defaultdict(int)
        for j in finished:
            codes[str((j.result or {}).get("code") or "not recorded")[:12]] += 1
        code = ", ".join(f"{c} ({n})" for c, n in sorted(codes.items()))
        experiments = ", ".join(sorted({j.experiment for j in jobs if j.experiment}))
        launched = " ".join(f"`{t}`" for t in task) or "(no multirun.yaml)"
        other = len(jobs) - len(finished)
        lines.append(
            f"| {sweep} | {experiments} | {launched} | {len(jobs)} | {len(finished)} | {reused} | {other} "
            f"| {code} |"
        )
    return "\n".join(lines) + "\n"
