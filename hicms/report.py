"""The report of experiment sweeps: PNG plots, markdown and CSV tables, the paper's table beside ours.

    python -m hicms.report outputs/reproduce --out outputs/report [--check] [--metric FIELD ...]

RUNS_DIR holds job folders of ``python -m hicms.experiment`` at any depth (each with result.json and
.hydra/overrides.yaml; sweep folders also hold multirun.yaml). Jobs are grouped by experiment into cells: one
cell is one sweep point (the job's overrides without ``seed``), drawn as an algorithm at one x value (and
panel). A cell's value is the mean over seeds of each seed's mean over its evaluation episodes, with the 95 %
t-interval over seeds.

A cell is complete when every seed its sweep planned (multirun.yaml) or ran has an ``ok`` result. Failed jobs,
job folders without result.json and planned jobs without a folder are listed by name, and their cells show as
incomplete: they are never averaged over the seeds that happen to be there. ``bound.json`` files of
``python -m hicms.bound`` anywhere under RUNS_DIR add completed missions as a percentage of the bound.
"""

from __future__ import annotations

import argparse
import csv
import filecmp
import functools
import itertools
import json
import math
import os
import re
import shutil
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from hydra.errors import HydraException
from omegaconf import OmegaConf

from hicms.algorithms import ALGORITHMS
from hicms.atomic import atomic_open, write_text
from hicms.cli import report_errors
from hicms.config import ConfigError, expand_sweep
from hicms.evaluate import EPISODE_FIELDS
from hicms.experiment import (
    EPISODE_X,
    NOT_IDENTITY,
    RESULT_FILE,
    code_commit,
    experiment_names,
    metric_value,
    pending_jobs,
)
from hicms.paper_results import PAPER_ALGORITHMS, PAPER_EXPERIMENTS, SCALABILITY
from hicms.run_config import writable_folder
from hicms.stats import mean_ci95

OK, FAILED, NO_RESULT, UNREADABLE, NOT_STARTED = (
    "ok",
    "failed",
    "no result.json (killed, or still running)",
    "unreadable result.json",
    "not started",
)
# the training-curve summary of convergence tables: mean training MCR over this share of the last episodes
TAIL_SHARE = 0.1
# unlearning, measured on each seed's training MCR: the peak of its rolling mean over ROLLING_EPISODES
# episodes against the mean of its last LAST_EPISODES; a seed unlearns where the drop exceeds the tolerance
ROLLING_EPISODES = 25
LAST_EPISODES = 50
UNLEARNING_TOLERANCE = 0.015
# the series every ratio table divides by the others: the paper claims HICMS over each baseline
HICMS_SERIES = "hicms"
# conf/config.yaml's algorithm, which a job without an algorithm override runs
DEFAULT_ALGORITHM = "hicms"
# Mode 1 before Mode 2 wherever modes are listed
_MODE_ORDER = {"common": 0, "burst": 1}
# overrides that cannot change a job's result: checkpoint cadence and hicms.experiment.NOT_IDENTITY's keys
# (resuming, the archive to reuse, where and how a job logs), but not the experiment's own keys, whose
# evaluation seed stride does change one
_NOT_RESULT = ("train.checkpoint_every", *(key for key in NOT_IDENTITY if key != "experiment"))


def _keys_pattern(*keys: str) -> re.Pattern[str]:
    """Matches each of ``keys`` and the keys below it."""
    return re.compile(r"^(" + "|".join(re.escape(key) for key in keys) + r")(\..*)?$")


# overrides that make no other job (what an archived job is known by), and no other sweep point: the seed too
_NOT_JOB = _keys_pattern(*_NOT_RESULT)
_NOT_POINT = _keys_pattern("seed", *_NOT_RESULT)
# overrides that do not change the problem an upper bound is computed for
_NOT_PROBLEM = re.compile(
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

    @property
    def point(self) -> frozenset[str]:
        """The sweep point: the overrides without the seed and those that cannot change a result."""
        return frozenset(o for o in self.overrides if not _NOT_POINT.match(override_key(o)))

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
    """Algorithm, seed, x and panel values from a job's saved .hydra/config.yaml (jobs without a result)."""
    try:
        cfg = OmegaConf.load(path)
        exp = cfg.get("experiment") or {}

        def select(key: str | None) -> Any:
            if key is None or key == EPISODE_X:
                return None
            node = OmegaConf.create({"v": OmegaConf.select(cfg, key)})
            return OmegaConf.to_container(node, resolve=True)["v"]

        return {
            "experiment": exp.get("name"),
            "algorithm": OmegaConf.select(cfg, "algorithm.name"),
            "seed": OmegaConf.select(cfg, "seed"),
            "x": select(exp.get("x")),
            "panel": select(exp.get("panel")),
            "spec": OmegaConf.to_container(exp, resolve=True),
        }
    except Exception:  # a damaged config still leaves the overrides to go by
        return {}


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


# ---------------------------------------------------------------------------------------------------- cells
@dataclass
class Cell:
    """One sweep point of an experiment: an algorithm at one x (and panel) value, over seeds."""

    experiment: str
    point: frozenset[str]
    jobs: list[Job]
    algorithm: str | None = None
    x: Any = None
    panel: Any = None
    extras: str = ""
    expected: set[int] = field(default_factory=set)
    runs: dict[int, Job] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    @property
    def series(self) -> str:
        return f"{self.algorithm} [{self.extras}]" if self.extras else str(self.algorithm)

    @property
    def complete(self) -> bool:
        return bool(self.runs) and self.expected <= set(self.runs)

    @property
    def known(self) -> bool:
        """True when some job told its algorithm and x (a cell of unstarted jobs only may not)."""
        return self.algorithm is not None and any(j.status != NOT_STARTED for j in self.jobs)

    def describe(self) -> str:
        where = f"x={self.x}" + (f", {self.panel}" if self.panel is not None else "")
        return f"{self.series} ({where})" if self.known else "{" + ", ".join(sorted(self.point)) + "}"


@dataclass
class Experiment:
    name: str
    spec: dict[str, Any]
    cells: list[Cell]
    # jobs without an ok result, and those that a later ok run of the same point and seed replaces
    unfinished: list[Job]
    superseded: list[Job]

    @property
    def metrics(self) -> list[str]:
        return list(self.spec.get("metrics") or ["completed", "mcr"])

    @property
    def curve(self) -> bool:
        return self.spec.get("x") == EPISODE_X


def _spec(name: str, jobs: list[Job]) -> dict[str, Any]:
    """The experiment section: from its newest job, else from conf/experiment as shipped."""
    for job in sorted(jobs, key=lambda j: -j.mtime):
        if job.spec:
            return job.spec
    try:
        from hicms.config import compose

        return OmegaConf.to_container(compose([f"+experiment={name}"]).experiment, resolve=True)
    except Exception:  # an experiment that is no longer shipped
        return {"name": name}


def build_experiments(jobs: list[Job]) -> list[Experiment]:
    by_experiment: dict[str, list[Job]] = defaultdict(list)
    for job in jobs:
        by_experiment[job.experiment].append(job)
    experiments = []
    order = {name: i for i, name in enumerate(PAPER_EXPERIMENTS)}
    for name in sorted(by_experiment, key=lambda n: (order.get(n, len(order)), n)):
        exp_jobs = by_experiment[name]
        seeds_of_sweep: dict[str, set[int]] = defaultdict(set)
        by_point: dict[frozenset[str], list[Job]] = defaultdict(list)
        for job in exp_jobs:
            if job.seed is not None:
                seeds_of_sweep[job.sweep].add(job.seed)
            by_point[job.point].append(job)
        cells = [_cell(name, point, cell_jobs, seeds_of_sweep) for point, cell_jobs in by_point.items()]
        _label_series(cells)
        done = {(job.point, seed) for c in cells for seed, job in c.runs.items()}
        unfinished = sorted((j for j in exp_jobs if j.status != OK), key=lambda j: j.name)
        experiments.append(
            Experiment(
                name,
                _spec(name, exp_jobs),
                cells,
                [j for j in unfinished if (j.point, j.seed) not in done],
                [j for j in unfinished if (j.point, j.seed) in done],
            )
        )
    return experiments


def _cell(name: str, point: frozenset[str], jobs: list[Job], seeds_of_sweep: dict[str, set[int]]) -> Cell:
    cell = Cell(name, point, jobs)
    informed = sorted(
        (j for j in jobs if j.algorithm is not None), key=lambda j: (j.status != OK, j.status == NOT_STARTED)
    )
    if informed:
        cell.algorithm = informed[0].algorithm
        source = next((j for j in informed if j.status != NOT_STARTED), informed[0])
        cell.x, cell.panel = source.x, source.panel
    for job in jobs:
        cell.expected |= seeds_of_sweep.get(job.sweep, set())
        if job.seed is not None:
            cell.expected.add(job.seed)
    for job in sorted((j for j in jobs if j.status == OK), key=lambda j: j.mtime):
        cell.runs[job.seed] = job  # the newest ok run of a seed wins
    for seed in sorted(cell.expected - set(cell.runs)):
        tried = [j for j in jobs if j.seed == seed]
        why = "; ".join(f"`{j.name}` {j.status}" for j in tried) if tried else "no job folder"
        cell.problems.append(f"seed {seed}: {why}")
    return cell


def _label_series(cells: list[Cell]) -> None:
    """Cells of one algorithm at one x and panel that differ in other overrides (a budget, say) are kept
    apart as separate series, labelled by the overrides that set them apart."""
    groups: dict[tuple, list[Cell]] = defaultdict(list)
    for cell in cells:
        groups[(cell.algorithm, _hashable(cell.x), _hashable(cell.panel))].append(cell)
    for group in groups.values():
        if len(group) > 1:
            shared = frozenset.intersection(*(c.point for c in group))
            for cell in group:
                cell.extras = " ".join(sorted(cell.point - shared)) or "default"


def _hashable(value: Any) -> Any:
    return json.dumps(value, sort_keys=True) if isinstance(value, dict | list) else value


def _same(a: Any, b: Any) -> bool:
    return _hashable(a) == _hashable(b)


# ----------------------------------------------------------------------------------------------- statistics
@dataclass
class Stat:
    """A cell's value over seeds: mean and 95 % half-width (None unless complete; ci None for one seed)."""

    mean: float | None
    ci95: float | None
    n: int
    expected: int
    complete: bool

    def text(self) -> str:
        if not self.complete:
            return f"incomplete ({self.n}/{self.expected} seeds)"
        if self.ci95 is None:
            return f"{fmt(self.mean)} (1 seed)"
        return f"{fmt(self.mean)} ± {fmt(self.ci95, like=self.mean)}"


def fmt(value: float | None, like: float | None = None) -> str:
    """Counts as whole numbers, rates with four decimals; ``like`` sets the precision (a CI like its mean)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    scale = abs(like if like is not None else value)
    if scale == 0:
        return "0"
    return f"{value:.0f}" if scale >= 10 else f"{value:.2f}" if scale >= 1 else f"{value:.4f}"


def peak_and_last(history: list[float]) -> tuple[float, float]:
    """The peak of a training curve's ``ROLLING_EPISODES``-episode rolling mean (the mean of the whole curve
    where it is shorter) and the mean of its last ``LAST_EPISODES`` episodes."""
    window = min(ROLLING_EPISODES, len(history))
    sums = [0.0, *itertools.accumulate(history)]
    peak = max((sums[i + window] - sums[i]) / window for i in range(len(history) - window + 1))
    last = history[-LAST_EPISODES:]
    return peak, sum(last) / len(last)


TRAINING_METRICS = ("train_tail", "train_peak", "train_last50")


def seed_value(job: Job, metric: str) -> float:
    """One seed's value: its mean over its evaluation episodes; of its training MCR curve for
    ``TRAINING_METRICS`` (``train_tail``: the mean of its last ``TAIL_SHARE`` of episodes, ``train_peak`` and
    ``train_last50``: ``peak_and_last``), NaN for a job without one (a rule-based algorithm)."""
    if metric in TRAINING_METRICS:
        history = [h["mcr"] for h in job.result.get("history") or []]
        if not history:
            return math.nan
        if metric == "train_tail":
            tail = history[-max(1, math.ceil(TAIL_SHARE * len(history))) :]
            return sum(tail) / len(tail)
        peak, last = peak_and_last(history)
        return peak if metric == "train_peak" else last
    episodes = job.result.get("episodes") or []
    try:
        values = [metric_value(e, metric) for e in episodes]
    except (KeyError, TypeError, ValueError) as err:
        # a finished job records every metric of its experiment: a missing one is a corrupt result.json
        raise ConfigError(
            f"job {job.name!r}: result.json has no number for metric {metric!r} ({type(err).__name__}: {err})"
        ) from None
    if not values:
        raise ConfigError(f"job {job.name!r}: result.json has no evaluation episodes")
    return sum(values) / len(values)


def has_metric(cell: Cell, metric: str) -> bool:
    """True when every finished seed of the cell recorded ``metric`` (a per-domain path may name a domain
    that another scenario of the experiment lacks)."""
    try:
        for job in cell.runs.values():
            seed_value(job, metric)
    except ValueError:
        return False
    return True


def recorded_anywhere(cells: list[Cell], metric: str) -> bool:
    """True when some cell has finished seeds that recorded ``metric``."""
    return any(c.runs and has_metric(c, metric) for c in cells)


def cell_stat(cell: Cell, metric: str) -> Stat:
    values = [seed_value(cell.runs[s], metric) for s in sorted(cell.runs)]
    n, expected = len(values), len(cell.expected)
    if not cell.complete:
        return Stat(None, None, n, expected, False)
    mean, ci = mean_ci95(values)
    return Stat(mean, ci, n, expected, True)


def curve_stats(cell: Cell, metric: str = "mcr") -> tuple[list[float], list[float]]:
    """Mean and 95 % half-width over seeds per training episode (the episodes every seed reached)."""
    histories = [[h[metric] for h in cell.runs[s].result.get("history") or []] for s in sorted(cell.runs)]
    length = min((len(h) for h in histories), default=0)
    means, cis = [], []
    for i in range(length):
        mean, ci = mean_ci95([h[i] for h in histories])
        means.append(mean)
        cis.append(0.0 if ci is None else ci)
    return means, cis


def sort_values(values) -> list:
    """x or panel values in order: numbers numerically, names naturally (k2 < k10; common before burst)."""
    values = list(values)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values if v is not None):
        return sorted(values, key=lambda v: (v is None, v if v is not None else 0))

    def natural(v):
        parts = [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(v))]
        return _MODE_ORDER.get(v, len(_MODE_ORDER)), parts

    return sorted(values, key=natural)


def _places(cells: list[Cell]) -> list[tuple[Any, Any]]:
    """The distinct (panel, x) values of the cells, in order."""
    panels = sort_values({_hashable(c.panel) for c in cells})
    xs = sort_values({_hashable(c.x) for c in cells})
    ordered = sorted(cells, key=lambda c: (panels.index(_hashable(c.panel)), xs.index(_hashable(c.x))))
    places: list[tuple[Any, Any]] = []
    for c in ordered:
        if not places or not (_same(places[-1][0], c.panel) and _same(places[-1][1], c.x)):
            places.append((c.panel, c.x))
    return places


def _series_order(cells: list[Cell]) -> list[str]:
    """Series in the order of hicms.algorithms (HICMS first), then by label."""
    first = {}
    for c in cells:
        rank = ALGORITHMS.index(c.algorithm) if c.algorithm in ALGORITHMS else len(ALGORITHMS)
        first.setdefault(c.series, (rank, c.series))
    return sorted(first, key=lambda s: first[s])


# ---------------------------------------------------------------------------------------------------- plots
def _color(algorithm: str | None):
    import matplotlib

    palette = matplotlib.colormaps["tab10"].colors
    index = ALGORITHMS.index(algorithm) if algorithm in ALGORITHMS else len(ALGORITHMS)
    return palette[index % len(palette)]


def plot_experiment(exp: Experiment, cells: list[Cell], path: Path, title: str) -> int:
    """One PNG: a row per panel, a column per metric, a line per series with its 95 % band over seeds.
    Returns how many incomplete cells it leaves out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = sort_values({_hashable(c.panel) for c in cells})
    metrics = ["mcr"] if exp.curve else exp.metrics
    # panels side by side when there is one metric, else a row of metrics per panel
    side = len(metrics) == 1
    rows, cols = (1, len(panels)) if side else (len(panels), len(metrics))
    fig, axes = plt.subplots(rows, cols, squeeze=False, figsize=(4.6 * cols, 3.4 * rows))
    xs = sort_values({_hashable(c.x) for c in cells})
    categorical = not exp.curve and not all(isinstance(v, int | float) for v in xs)
    left_out = sum(not c.complete for c in cells)
    for row, panel in enumerate(panels):
        for col, metric in enumerate(metrics):
            ax = axes[0][row] if side else axes[row][col]
            for k, series in enumerate(_series_order(cells)):
                mine = [c for c in cells if c.series == series and _same(c.panel, panel) and c.complete]
                if not mine:
                    continue
                color = _color(mine[0].algorithm)
                ls = ["-", "--", ":", "-."][k % 4] if mine[0].extras else "-"
                if exp.curve:
                    mean, ci = curve_stats(mine[0], metric)
                    x = list(range(len(mean)))
                    ax.plot(x, mean, lw=1.2, color=color, ls=ls, label=series)
                else:
                    mine.sort(key=lambda c: xs.index(_hashable(c.x)))
                    stats = [cell_stat(c, metric) for c in mine]
                    x = [xs.index(_hashable(c.x)) if categorical else c.x for c in mine]
                    mean, ci = [s.mean for s in stats], [s.ci95 or 0.0 for s in stats]
                    ax.errorbar(
                        x,
                        mean,
                        yerr=ci,
                        marker="o",
                        ms=4,
                        lw=1.2,
                        capsize=3,
                        color=color,
                        ls=ls,
                        label=series,
                    )
                ax.fill_between(
                    x,
                    [m - c for m, c in zip(mean, ci, strict=True)],
                    [m + c for m, c in zip(mean, ci, strict=True)],
                    color=color,
                    alpha=0.18,
                )
            if categorical:
                ax.set_xticks(range(len(xs)), [str(v) for v in xs])
            ax.set_xlabel(exp.spec.get("x_label") or exp.spec.get("x") or "x")
            ax.set_ylabel("training MCR" if exp.curve else metric)
            if panel is not None:
                name = (exp.spec.get("panel") or "panel").removesuffix(".name")
                ax.set_title(f"{name}: {panel}", fontsize=9)
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    note = f" ({left_out} incomplete {'point' if left_out == 1 else 'points'} not drawn)" if left_out else ""
    fig.suptitle(f"{title}{note}", fontsize=10)
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, dpi=120, format="png")
    plt.close(fig)
    return left_out


# ---------------------------------------------------------------------------------------------------- tables
def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def experiment_tables(
    exp: Experiment, cells: list[Cell], extra_metrics: tuple[str, ...] = ()
) -> tuple[str, list[dict[str, Any]]]:
    """Markdown (one table per metric: rows panel and x, columns series) and CSV rows of every cell; the
    experiment's metrics, then each of ``extra_metrics`` that some cell recorded."""
    series = _series_order(cells)
    places = _places(cells)
    metrics = (["train_tail"] if exp.curve else []) + exp.metrics
    extra = [m for m in extra_metrics if m not in metrics and recorded_anywhere(cells, m)]
    metrics += extra
    has_panel = any(c.panel is not None for c in cells)
    keys = ([exp.spec.get("panel") or "panel"] if has_panel else []) + (
        [] if exp.curve else [exp.spec.get("x") or "x"]
    )

    def row_key(panel, x) -> list[str]:
        return ([str(panel)] if has_panel else []) + ([] if exp.curve else [str(x)])

    text, rows = [], []
    for metric in metrics:
        label = f"training MCR, last {TAIL_SHARE:.0%} of episodes" if metric == "train_tail" else metric
        head = keys + series
        body, means = [], []
        for panel, x in places:
            line = row_key(panel, x)
            means.append({})
            for s in series:
                cell = next(
                    (c for c in cells if c.series == s and _same(c.panel, panel) and _same(c.x, x)), None
                )
                # an extra metric may be missing where the scenario lacks its domain; the experiment's own
                # metrics every job records (hicms.experiment.experiment_config checks their domains)
                if cell is None or (metric in extra and not has_metric(cell, metric)):
                    line.append("")
                    continue
                stat = cell_stat(cell, metric)
                line.append(stat.text())
                means[-1][s] = stat.mean
                rows.append(
                    {
                        "experiment": exp.name,
                        "panel": cell.panel,
                        "x": cell.x,
                        "series": s,
                        "algorithm": cell.algorithm,
                        "metric": metric,
                        "n_seeds": stat.n,
                        "expected_seeds": stat.expected,
                        "status": "ok" if stat.complete else "incomplete",
                        "mean": stat.mean,
                        "ci95": stat.ci95,
                    }
                )
            body.append(line)
        text.append(f"**{label}** (mean ± 95 % CI over seeds)\n\n" + markdown_table(head, body))
        if metric in exp.metrics and (
            ratios := ratio_table(series, keys, [row_key(*p) for p in places], means)
        ):
            text.append(f"**{label}: HICMS / baseline** (ratio of the means over seeds)\n\n" + ratios)
    return "\n\n".join(text), rows


def learning_table(cells: list[Cell]) -> tuple[str, list[dict[str, Any]]]:
    """Unlearning as a measured property: for every cell of a learned algorithm (one whose runs have
    training curves), the peak of the rolling-mean training MCR and the mean of the last episodes over
    seeds, the largest drop of a seed from its own peak, and how many seeds drop by more than
    ``UNLEARNING_TOLERANCE``."""
    learned = [c for c in cells if c.runs and any(j.result.get("history") for j in c.runs.values())]
    if not learned:
        return "", []
    has_panel = any(c.panel is not None for c in learned)
    order = {p: i for i, p in enumerate(_places(learned))}
    series = {s: i for i, s in enumerate(_series_order(learned))}
    body, rows = [], []
    for cell in sorted(learned, key=lambda c: (order[(c.panel, c.x)], series[c.series])):
        curves = {s: [h["mcr"] for h in j.result.get("history") or []] for s, j in sorted(cell.runs.items())}
        per_seed = {s: peak_and_last(h) for s, h in curves.items() if h}
        drops = [peak - last for peak, last in per_seed.values()]
        peak, last = cell_stat(cell, "train_peak"), cell_stat(cell, "train_last50")
        unlearning = sum(d > UNLEARNING_TOLERANCE for d in drops)
        place = ([str(cell.panel)] if has_panel else []) + [str(cell.x)]
        body.append(
            [*place, cell.series, peak.text(), last.text(), f"{max(drops):.4f}", f"{unlearning}/{len(drops)}"]
        )
        for metric, stat in (("train_peak", peak), ("train_last50", last)):
            rows.append(
                {
                    "panel": cell.panel,
                    "x": cell.x,
                    "series": cell.series,
                    "algorithm": cell.algorithm,
                    "metric": metric,
                    "n_seeds": stat.n,
                    "expected_seeds": stat.expected,
                    "status": "ok" if stat.complete else "incomplete",
                    "mean": stat.mean,
                    "ci95": stat.ci95,
                    "max_drop": max(drops),
                    "unlearning_seeds": unlearning,
                }
            )
    head = (["panel"] if has_panel else []) + [
        "x",
        "series",
        f"peak of {ROLLING_EPISODES}-episode mean",
        f"last {LAST_EPISODES} episodes",
        "largest seed drop",
        f"seeds dropping > {UNLEARNING_TOLERANCE}",
    ]
    text = (
        f"**Unlearning: training MCR, peak of the {ROLLING_EPISODES}-episode rolling mean against the mean "
        f"of the last {LAST_EPISODES} episodes** (mean ± 95 % CI over seeds; a seed's drop is its own peak "
        f"less its own last-{LAST_EPISODES} mean)\n\n" + markdown_table(head, body)
    )
    return text, rows


def ratio_table(
    series: list[str], keys: list[str], row_keys: list[list[str]], means: list[dict[str, float | None]]
) -> str:
    """HICMS's mean over each other series' at every place (the paper's claims are such ratios), from the
    means of the metric's own table (``means[i]``: series -> mean at the place ``row_keys[i]`` names); empty
    without a plain HICMS series beside another, a dash where either cell is missing, incomplete or zero."""
    if HICMS_SERIES not in series or len(series) < 2:
        return ""
    others = [s for s in series if s != HICMS_SERIES]
    body = []
    for key, at in zip(row_keys, means, strict=True):
        ours = at.get(HICMS_SERIES)
        body.append(key + [_ratio(ours / at[s] if ours is not None and at.get(s) else None) for s in others])
    return markdown_table(keys + others, body)


def _n_domains(cell: Cell) -> int | None:
    result = next(iter(cell.runs.values())).result if cell.runs else None
    if result and result.get("n_domains"):
        return int(result["n_domains"])
    match = re.fullmatch(r"k(\d+)", str(cell.x))
    return int(match.group(1)) if match else None


def paper_comparison(cells: list[Cell]) -> tuple[str, list[dict[str, Any]]]:
    """The scalability table beside the paper's: completed missions and HICMS/baseline ratios, per mode."""
    text, rows = [], []
    series = _series_order(cells)
    titles = {"common": "Mode 1 (common missions)", "burst": "Mode 2 (common + burst; common/burst split)"}
    for mode in sort_values({c.panel for c in cells}):
        paper = SCALABILITY.get(mode, {})
        mine = [c for c in cells if c.panel == mode]
        algorithm_of = {c.series: c.algorithm for c in mine}
        baselines = [s for s in series if algorithm_of.get(s) != "hicms"]
        head = ["K"] + [f"{s} {side}" for s in series for side in ("ours", "paper")]
        ratio_head = ["K"] + [h for s in baselines for h in (f"HICMS/{s} ours", "paper")]
        body, ratio_body = [], []
        for k in sort_values({k for c in mine if (k := _n_domains(c)) is not None}):
            at_k = {c.series: c for c in mine if _n_domains(c) == k}
            line, ratio_line, means = [str(k)], [str(k)], {}
            for s in series:
                cell = at_k.get(s)
                stat = cell_stat(cell, "completed") if cell else None
                means[s] = stat.mean if stat and stat.complete else None
                ours = stat.text() if stat else ""
                if stat and stat.complete and mode == "burst":
                    ours += (
                        f" ({fmt(cell_stat(cell, 'completed_common').mean)}/"
                        f"{fmt(cell_stat(cell, 'completed_burst').mean)})"
                    )
                published = paper.get(k, {}).get(algorithm_of.get(s))
                line += [ours, _paper_text(published)]
                rows.append(
                    {
                        "mode": mode,
                        "K": k,
                        "series": s,
                        "ours_mean": means[s],
                        "ours_ci95": stat.ci95 if stat and stat.complete else None,
                        "status": "" if stat is None else "ok" if stat.complete else "incomplete",
                        "paper": published.total if published else None,
                    }
                )
            for s in baselines:
                cell = at_k.get(s)
                hicms = next(
                    (
                        h
                        for h, c in at_k.items()
                        if c.algorithm == "hicms" and cell is not None and c.extras == cell.extras
                    ),
                    None,
                )
                ours = means[hicms] / means[s] if hicms and means.get(hicms) and means.get(s) else None
                p_h, p_b = paper.get(k, {}).get("hicms"), paper.get(k, {}).get(algorithm_of.get(s))
                theirs = p_h.total / p_b.total if p_h and p_b else None
                ratio_line += [_ratio(ours), _ratio(theirs)]
                rows.append(
                    {
                        "mode": mode,
                        "K": k,
                        "series": f"hicms/{s}",
                        "ours_mean": ours,
                        "ours_ci95": None,
                        "status": "ok" if ours is not None else "",
                        "paper": theirs,
                    }
                )
            body.append(line)
            ratio_body.append(ratio_line)
        title = titles.get(mode, str(mode))
        text.append(f"**{title}: total completed missions**\n\n" + markdown_table(head, body))
        text.append(
            f"**{title}: ratio HICMS / baseline** (ours from the means over seeds)\n\n"
            + markdown_table(ratio_head, ratio_body)
        )
    missing = [a for a in PAPER_ALGORITHMS if a not in {c.algorithm for c in cells}]
    if missing:
        text.append(f"Not in these runs: {', '.join(missing)}.")
    return "\n\n".join(text), rows


def _paper_text(value) -> str:
    if value is None:
        return "—"
    return f"{value.total} ({value.common}/{value.burst})" if value.common is not None else str(value.total)


def _ratio(value: float | None) -> str:
    return "—" if value is None else f"{value:.3f}"


# ---------------------------------------------------------------------------------------------------- bounds
@dataclass
class Bound:
    scenario: str
    mode: str
    seed: int
    completed: float
    problem: str


def problem_of(overrides) -> str:
    """The overrides that change the problem instance (not the algorithm, seed, scenario, mode, budgets)."""
    return " ".join(sorted(o for o in overrides if not _NOT_PROBLEM.match(override_key(o))))


def gather_bounds(root: Path) -> list[Bound]:
    bounds = []
    for path in find_files(root, "bound.json")["bound.json"]:
        try:
            data = json.loads(path.read_text())
            overrides_file = path.parent / ".hydra" / "overrides.yaml"
            overrides = [str(o) for o in OmegaConf.load(overrides_file)] if overrides_file.is_file() else []
            bounds.append(
                Bound(
                    str(data["scenario"]),
                    str(data["mode"]),
                    int(data["seed"]),
                    float(data["bound_completed"]),
                    problem_of(overrides),
                )
            )
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            continue
    return bounds


def bound_table(exp: Experiment, bounds: list[Bound]) -> tuple[str, list[dict[str, Any]]]:
    """Completed missions as a percentage of the upper bound: per evaluation episode where a bound was
    computed for that episode's mission draw, else against the mean bound of the same problem (marked *)."""
    percents: dict[tuple, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    approx: set[tuple] = set()
    for cell in (c for c in exp.cells if c.complete):
        for job in cell.runs.values():
            res = job.result
            key = (res["scenario"], res["mode"], problem_of(job.overrides))
            same = {b.seed: b.completed for b in bounds if (b.scenario, b.mode, b.problem) == key}
            if not same:
                continue
            matched = [100.0 * e["completed"] / same[e["seed"]] for e in res["episodes"] if e["seed"] in same]
            if not matched:
                approx.add((key, cell.series))
                mean_bound = sum(same.values()) / len(same)
                matched = [100.0 * e["completed"] / mean_bound for e in res["episodes"]]
            percents[key][cell.series].append(sum(matched) / len(matched))
    if not percents:
        return "", []
    series = _series_order(exp.cells)
    scenarios = sort_values({k[0] for k in percents})
    head = ["scenario", "mode", "problem overrides", "mean bound"] + series
    body, rows = [], []
    for key in sorted(percents, key=lambda k: (scenarios.index(k[0]), _MODE_ORDER.get(k[1], 2), k[2])):
        same = [b.completed for b in bounds if (b.scenario, b.mode, b.problem) == key]
        line = [key[0], key[1], key[2] or "—", fmt(sum(same) / len(same))]
        for s in series:
            values = percents[key].get(s)
            if not values:
                line.append("")
                continue
            mean, ci = mean_ci95(values)
            mark = "*" if (key, s) in approx else ""
            line.append(f"{mean:.1f} %{mark}" + (f" ± {ci:.1f}" if ci is not None else ""))
            rows.append(
                {
                    "experiment": exp.name,
                    "scenario": key[0],
                    "mode": key[1],
                    "problem": key[2],
                    "series": s,
                    "percent_of_bound": mean,
                    "ci95": ci,
                    "matched_draws": (key, s) not in approx,
                }
            )
        body.append(line)
    note = (
        "\n\n\\* no bound for these evaluation draws: against the mean bound of other draws of the same "
        "problem"
        if approx
        else ""
    )
    return (
        "**Completed missions as % of the LP upper bound** (python -m hicms.bound; mean ± 95 % CI over "
        "seeds)\n\n" + markdown_table(head, body) + note
    ), rows


# ---------------------------------------------------------------------------------------------------- report
def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    if not rows:
        return
    names = list(dict.fromkeys(k for row in rows for k in row))
    with atomic_open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=names)
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)


def _code_line(cells: list[Cell]) -> str:
    """Which code made the runs shown: each job's recorded commit, counted (results written before
    result.json recorded one count as not recorded)."""
    counts: dict[str, int] = defaultdict(int)
    for cell in cells:
        for job in cell.runs.values():
            counts[(job.result or {}).get("code") or "not recorded"] += 1
    return (
        "Code of the runs: " + ", ".join(f"`{code}` ({n} jobs)" for code, n in sorted(counts.items())) + ".\n"
    )


def _incomplete_section(experiments: list[Experiment]) -> tuple[list[str], list[str]]:
    """The report's lines on unfinished runs, and the problems (named jobs and cells) for ``--check``."""
    jobs_left = [f"{e.name}: {j.text()}" for e in experiments for j in e.unfinished]
    cells_left = [
        f"{e.name}: {c.describe()}: " + "; ".join(c.problems)
        for e in experiments
        for c in e.cells
        if c.problems
    ]
    superseded = [f"{e.name}: {j.text()}" for e in experiments for j in e.superseded]
    lines = []
    if jobs_left or cells_left:
        lines.append(
            "## Incomplete runs\n\nThe cells below miss seeds; they show as incomplete and are left "
            "out of the plots, never averaged over the seeds that are there.\n"
        )
        if jobs_left:
            lines += ["Jobs that did not finish:\n", *[f"- {p}" for p in jobs_left], ""]
        if cells_left:
            lines += ["Incomplete cells:\n", *[f"- {p}" for p in cells_left], ""]
    else:
        lines.append("Every planned job finished with status ok.\n")
    if superseded:
        lines += [
            "Earlier runs that a later ok run of the same point replaces:\n",
            *[f"- {p}" for p in superseded],
            "",
        ]
    return lines, jobs_left + cells_left


def _runs_root(runs_dir: str | Path) -> Path:
    root = Path(runs_dir).resolve()
    if not root.is_dir():
        raise ConfigError(f"RUNS_DIR={str(runs_dir)!r}: no such folder")
    return root


def make_report(
    runs_dir: str | Path, out: str | Path | None = None, metrics: tuple[str, ...] | list[str] = ()
) -> dict[str, Any]:
    """Write report.md, one PNG per plot and CSV tables into ``out``; returns the files and the problems.
    ``metrics`` adds tables of evaluation-episode fields beyond each experiment's own ``experiment.metrics``
    (such as ``per_domain.D2.completed``) wherever the runs recorded them."""
    root = _runs_root(runs_dir)
    out = writable_folder("--out", out if out is not None else root / "report")
    experiments = build_experiments(gather(root))
    metrics = tuple(metrics)
    for metric in metrics:
        if not any(recorded_anywhere(e.cells, metric) for e in experiments):
            raise ConfigError(
                f"--metric={metric!r}: no finished run under {runs_dir} recorded it as a number (an "
                "evaluation episode's field, such as completed, or a path such as per_domain.D2.completed)"
            )
    bounds = gather_bounds(root)
    lines = [
        f"# hicms experiment report\n\nRuns: `{root}` ({len(experiments)} experiments); report written "
        f"by the code at commit {code_commit() or 'unknown'}; each experiment names the code of its runs.\n"
    ]
    incomplete, problems = _incomplete_section(experiments)
    lines += incomplete
    files: dict[str, list[str]] = defaultdict(list)
    for exp in experiments:
        spec = exp.spec
        lines.append(f"## {exp.name}: {spec.get('title') or ''}\n")
        cells = [c for c in exp.cells if c.known]
        if not cells:
            lines.append("No job of this experiment has started.\n")
            continue
        lines.append(_code_line(cells))
        for plot_name, algorithms in (spec.get("plots") or {"": None}).items():
            chosen = [c for c in cells if algorithms is None or c.algorithm in algorithms]
            if not chosen:
                continue
            stem = f"{exp.name}_{plot_name}" if plot_name else exp.name
            title = spec.get("title") or exp.name
            plot_experiment(
                exp, chosen, out / f"{stem}.png", f"{title} ({plot_name})" if plot_name else title
            )
            files["png"].append(f"{stem}.png")
            lines.append(f"![{stem}]({stem}.png)\n")
        tables = [(exp.name, experiment_tables(exp, cells, metrics))]
        tables.append((f"{exp.name}_learning", learning_table(cells)))
        if exp.name == "scalability":
            tables.append(("scalability_vs_paper", paper_comparison(cells)))
        tables.append((f"{exp.name}_bound", bound_table(exp, bounds)))
        for stem, (table, rows) in tables:
            if not table:
                continue
            if stem == "scalability_vs_paper":
                lines.append(
                    "### Beside the paper's table\n\nOur stations, orbits and geometry differ from "
                    "the paper's (docs/model.md): the orderings and ratios are what should "
                    "reproduce.\n"
                )
            lines.append(table + "\n")
            write_csv(rows, out / f"{stem}.csv")
            files["csv"].append(f"{stem}.csv")
    if not bounds:
        lines.append(
            "No bound.json under the runs folder: run `python -m hicms.bound` there for the "
            "percentage of the upper bound (docs/experiments.md).\n"
        )
    write_text(out / "report.md", "\n".join(lines))
    return {
        "out": str(out),
        "report": str(out / "report.md"),
        "files": dict(files),
        "problems": problems,
        "experiments": [e.name for e in experiments],
    }


def archive_runs(runs_dir: str | Path, dest: str | Path) -> int:
    """Copy what a report needs from every sweep under ``runs_dir`` into ``dest``, in the same layout
    (linked sweeps become folders): each sweep's multirun.yaml and each job's result.json and .hydra
    overrides and config, a few hundred kB per sweep, small enough to commit. The report of the archive is
    the report of the runs, and a job of the same configuration run with ``train.reuse_from=DEST`` takes
    its result (``hicms.experiment.run_point``). Returns the number of files copied.

    A file already in ``dest`` is replaced only by one of the same job or sweep (``_archived_as``), as when
    a sweep is archived again once more of its jobs finished. Sweeps of another machine laid out alike (job
    folders 0, 1, ... of other seeds) would replace other jobs' results: that is refused before anything is
    copied, naming the files, so each machine's sweeps go into a folder of their own under one archive."""
    root = _runs_root(runs_dir)
    files = find_files(root, RESULT_FILE, "multirun.yaml", "overrides.yaml", "config.yaml")
    chosen = (
        files[RESULT_FILE]
        + files["multirun.yaml"]
        + [p for name in ("overrides.yaml", "config.yaml") for p in files[name] if p.parent.name == ".hydra"]
    )
    copies = [(path, Path(dest) / path.relative_to(root)) for path in chosen]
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
    for path, target in copies:
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    return len(copies)


def _archived_as(path: Path) -> Any:
    """What an archived file stands for: a sweep's multirun.yaml for the jobs it plans, a job's result.json
    and .hydra files for the job, each job as its overrides without those that cannot change its result
    (``_NOT_JOB``): the same job whatever archive it is reused from, or where it ran."""
    if path.name == "multirun.yaml":
        planned = planned_jobs(path)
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
    return frozenset(o for o in overrides if not _NOT_JOB.match(override_key(o)))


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
    root = _runs_root(runs_dir)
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


@functools.partial(report_errors, prog="python -m hicms.report")
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m hicms.report", description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "runs_dir", metavar="RUNS_DIR", help="folder with the sweep folders of python -m hicms.experiment"
    )
    parser.add_argument("--out", default=None, help="report folder (default RUNS_DIR/report)")
    parser.add_argument(
        "--check", action="store_true", help="exit with status 1 when a run failed or is missing"
    )
    parser.add_argument(
        "--archive",
        metavar="DEST",
        default=None,
        help="instead of a report, copy the runs' result files into DEST (to commit)",
    )
    parser.add_argument(
        "--pending",
        nargs="*",
        metavar="EXPERIMENT",
        default=None,
        help="instead of a report, count the jobs of these experiments' sweeps (default: all, "
        "each with every --override) that have no finished result under RUNS_DIR",
    )
    parser.add_argument(
        "--override",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a Hydra override of every sweep, for --pending (make reproduce: eval.episodes=5)",
    )
    parser.add_argument(
        "--metric",
        action="append",
        default=[],
        metavar="FIELD",
        help="also tabulate this evaluation-episode field for every experiment whose runs recorded it, "
        "e.g. per_domain.D2.completed (repeatable)",
    )
    args = parser.parse_args(argv)
    if args.pending is not None:
        try:
            print(pending_table(args.runs_dir, args.pending or experiment_names(), args.override))
        except HydraException as err:  # an override or experiment Hydra cannot compose
            raise ConfigError(f"--override: {err}") from err
        return 0
    if args.archive is not None:
        writable_folder("--archive", args.archive)
        print(f"archived {archive_runs(args.runs_dir, args.archive)} files into {args.archive}")
        return 0
    summary = make_report(args.runs_dir, args.out, args.metric)
    found = ", ".join(summary["experiments"]) or "no experiments found"
    print(f"report: {summary['report']} ({found})")
    for problem in summary["problems"]:
        print(f"incomplete: {problem}")
    return 1 if args.check and summary["problems"] else 0


if __name__ == "__main__":
    sys.exit(main())
