"""Finding a runs folder's jobs: each job folder's result, overrides and sweep point, the jobs its sweep
planned, and the override helpers."""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from omegaconf import OmegaConf

from hicms.config import ConfigError, expand_sweep
from hicms.experiment import (
    NOT_IDENTITY,
    RESULT_FILE,
    point_of,
)
from hicms.missions import EPISODE_FIELDS

OK, FAILED, NO_RESULT, UNREADABLE, NOT_STARTED = (
    "ok",
    "failed",
    "no result.json (killed, or still running)",
    "unreadable result.json",
    "not started",
)
# conf/config.yaml's algorithm, which a job without an algorithm override runs
DEFAULT_ALGORITHM = "hicms"
# overrides that cannot change a job's result: checkpoint cadence and hicms.experiment.NOT_IDENTITY's keys
# (resuming, the archive to reuse, where and how a job logs), but not the experiment's own keys, whose
# evaluation seed stride does change one
_NOT_RESULT = ("train.checkpoint_every", *(key for key in NOT_IDENTITY if key != "experiment"))


def _keys_pattern(*keys: str) -> re.Pattern[str]:
    """Matches each of ``keys`` and the keys below it."""
    return re.compile(r"^(" + "|".join(re.escape(key) for key in keys) + r")(\..*)?$")


# overrides that make no other job (what an archived job is known by), and no other sweep point: the seed too
NOT_JOB = _keys_pattern(*_NOT_RESULT)
NOT_POINT = _keys_pattern("seed", *_NOT_RESULT)
# overrides that do not change the problem an upper bound is computed for
NOT_PROBLEM = re.compile(
    r"^(experiment|algorithm|seed|scenario|mode|train|eval|logger|device|checkpoint|bound|hydra)(\.|$)"
)


def override_key(override: str) -> str:
    return re.sub(r"^[~+]+", "", override.split("=", 1)[0])


def override_value(overrides: list[str] | tuple[str, ...], key: str) -> str | None:
    for o in overrides:
        if override_key(o) == key and "=" in o:
            return o.split("=", 1)[1]
    return None


# ------------------------------------------------------------------------------------------- gathering runs
def runs_root(runs_dir: str | Path) -> Path:
    root = Path(runs_dir).resolve()
    if not root.is_dir():
        raise ConfigError(f"RUNS_DIR={str(runs_dir)!r}: no such folder")
    return root


@dataclass
class Job:
    """One sweep job: a job folder, or a job its sweep planned that has no folder."""

    name: str
    sweep: str
    overrides: tuple[str, ...]
    status: str
    experiment: str | None
    algorithm: str | None = None
    seed: int | None = None
    x: Any = None
    panel: Any = None
    result: dict[str, Any] | None = None
    spec: dict[str, Any] | None = None
    error: str | None = None
    mtime: float = 0.0
    folder: Path | None = None  # the job folder; None for a planned job without one

    @property
    def point(self) -> frozenset[str]:
        """The sweep point: the overrides without the seed and those that cannot change a result."""
        return frozenset(o for o in self.overrides if not NOT_POINT.match(override_key(o)))

    def text(self) -> str:
        return f"`{self.name}` ({' '.join(self.overrides)}): {self.status}" + (
            f": {self.error}" if self.error else ""
        )


def _rel(root: Path, path: Path) -> str:
    """A folder's name in the report: its path from RUNS_DIR's parent (it starts with RUNS_DIR's name)."""
    return path.relative_to(root.parent).as_posix()


def _sweep_of(root: Path, job_dir: Path) -> str:
    """The sweep folder of a job: the nearest one up with multirun.yaml, else the job's parent folder."""
    for parent in [job_dir, *job_dir.parents]:
        if (parent / "multirun.yaml").is_file():
            return _rel(root, parent)
        if parent == root:
            break
    return _rel(root, job_dir.parent)


def _from_config(path: Path) -> dict[str, Any]:
    """Algorithm, seed, x and panel values from a job's saved .hydra/config.yaml (jobs without a result), as
    the job itself records them (``point_of``)."""
    try:
        point = point_of(OmegaConf.load(path))
    except Exception:  # a damaged config still leaves the overrides to go by
        return {}
    return {k: point[k] for k in POINT_FIELDS}


POINT_FIELDS = ("experiment", "algorithm", "seed", "x", "panel", "spec")


def result_problem(result: Any) -> str | None:
    """What makes a result.json unusable (not a mapping, a point field of the wrong type, a finished job's
    episodes missing or out of range), or None: such a job is reported as unreadable, never tabulated."""
    if not isinstance(result, dict):
        return f"a {type(result).__name__}, not a mapping"
    types = {"experiment": str, "algorithm": str, "status": str, "spec": dict, "seed": int}
    for key, kind in types.items():
        value = result.get(key)
        if value is not None and (not isinstance(value, kind) or isinstance(value, bool)):
            return f"{key}={value!r}: expected a {kind.__name__}"
    for key in ("x", "panel"):
        value = result.get(key)
        if value is not None and not isinstance(value, str | int | float):
            return f"{key}={value!r}: expected a number or a string"
    if result.get("status") != OK:
        return None
    episodes = result.get("episodes")
    if not isinstance(episodes, list) or not episodes or not all(isinstance(e, dict) for e in episodes):
        return "a finished job without its evaluation episodes"
    # a field a metric needs but the result lacks is named where the metric is read (``seed_value``)
    for i, episode in enumerate(episodes):
        for name in (f for f in EPISODE_FIELDS if f in episode):
            value = episode[name]
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                return f"episodes[{i}].{name}={value!r}: expected a count"
        mcr = episode.get("mcr", 0.0)
        if not isinstance(mcr, int | float) or isinstance(mcr, bool) or not 0.0 <= mcr <= 1.0:
            return f"episodes[{i}].mcr={mcr!r}: expected a rate in [0, 1]"
    return None


def read_yaml(path: Path) -> Any:
    """A small YAML file as plain data, through libyaml when present (Hydra's record of every job is read)."""
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    return yaml.load(path.read_text(), Loader=loader)


def read_job(root: Path, job_dir: Path) -> Job | None:
    """The job in ``job_dir``, or None when the folder is not an experiment job (e.g. a bound run)."""
    hydra_dir = job_dir / ".hydra"
    overrides: list[str] = []
    if (hydra_dir / "overrides.yaml").is_file():
        overrides = [str(o) for o in read_yaml(hydra_dir / "overrides.yaml") or []]
    result, status, error = None, NO_RESULT, None
    result_path = job_dir / RESULT_FILE
    if result_path.is_file():
        try:
            result = json.loads(result_path.read_text())
            problem = result_problem(result)
            if problem is not None:
                raise ValueError(problem)
            status = OK if result.get("status") == OK else FAILED
            error = None if status == OK else str(result.get("error", "no error recorded"))
        except ValueError as err:  # not text, not JSON, or not a result
            result, status, error = None, UNREADABLE, f"{result_path}: {err}"
    # a result records its point (hicms.experiment.point_of); the saved config, slow to parse, is read only for
    # a job without one
    recorded = result is not None and all(k in result for k in POINT_FIELDS)
    config = hydra_dir / "config.yaml"
    info = _from_config(config) if config.is_file() and not recorded else {}
    if result is not None:
        overrides = overrides or [str(o) for o in result.get("overrides", [])]
        info.update(
            {
                k: result[k]
                for k in ("experiment", "algorithm", "seed", "x", "panel")
                if result.get(k) is not None
            }
        )
        if result.get("spec"):
            info["spec"] = result["spec"]
    experiment = info.get("experiment") or override_value(overrides, "experiment")
    if experiment is None:
        return None
    seed = info.get("seed") if info.get("seed") is not None else override_value(overrides, "seed")
    return Job(
        name=_rel(root, job_dir),
        sweep=_sweep_of(root, job_dir),
        overrides=tuple(overrides),
        status=status,
        experiment=str(experiment),
        algorithm=info.get("algorithm") or override_value(overrides, "algorithm"),
        seed=None if seed is None else int(seed),
        x=info.get("x"),
        panel=info.get("panel"),
        result=result,
        spec=info.get("spec"),
        folder=job_dir,
        error=error,
        mtime=result_path.stat().st_mtime if result_path.is_file() else 0.0,
    )


def planned_jobs(multirun: dict[str, Any]) -> list[tuple[str, ...]]:
    """Every job's overrides as the sweep whose ``multirun.yaml`` holds ``multirun`` launched them (Hydra's
    basic sweeper).

    An empty list when the sweep cannot be expanded here (another sweeper, or a config group gone)."""
    try:
        hydra = multirun["hydra"]
        if not str(hydra["sweeper"].get("_target_", "")).endswith("BasicSweeper"):
            return []
        params = hydra["sweeper"].get("params") or {}
        task = [str(o) for o in hydra["overrides"].get("task") or []]
        return [tuple(job) for job in expand_sweep([f"{k}={v}" for k, v in params.items()] + task)]
    except Exception:  # the jobs found on disk still define the sweep
        return []


def find_files(root: Path, *names: str) -> dict[str, list[Path]]:
    """Every file with one of ``names`` under ``root``, sorted, in one walk that follows symbolic links to
    folders (so that sweeps kept elsewhere can be linked into one runs folder), each real folder once."""
    found: dict[str, list[Path]] = {name: [] for name in names}
    seen = set()
    for folder, subdirs, files in os.walk(root, followlinks=True):
        real = os.path.realpath(folder)
        if real in seen:
            subdirs[:] = []
            continue
        seen.add(real)
        for name in found.keys() & set(files):
            found[name].append(Path(folder) / name)
    return {name: sorted(paths) for name, paths in found.items()}


def gather(root: Path) -> list[Job]:
    """Every experiment job under ``root``, with the planned jobs that never got a folder."""
    files = find_files(root, RESULT_FILE, "overrides.yaml", "multirun.yaml")
    dirs = {p.parent for p in files[RESULT_FILE]}
    dirs |= {p.parent.parent for p in files["overrides.yaml"] if p.parent.name == ".hydra"}
    jobs = [job for d in sorted(dirs) if (job := read_job(root, d)) is not None]
    for multirun in files["multirun.yaml"]:
        sweep = _rel(root, multirun.parent)
        have = {frozenset(j.overrides) for j in jobs if j.sweep == sweep}
        record = read_yaml(multirun) or {}
        experiment = (record.get("experiment") or {}).get("name")
        for num, overrides in enumerate(planned_jobs(record)):
            name = override_value(overrides, "experiment") or experiment
            if frozenset(overrides) in have or name is None:
                continue
            seed = override_value(overrides, "seed")
            jobs.append(
                Job(
                    name=f"{sweep}/{num}",
                    sweep=sweep,
                    overrides=overrides,
                    status=NOT_STARTED,
                    experiment=str(name),
                    algorithm=override_value(overrides, "algorithm"),
                    seed=None if seed is None else int(seed),
                )
            )
    return jobs
