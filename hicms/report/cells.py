"""Jobs grouped into experiments and cells (one sweep point over seeds), and the statistics of a cell: each
seed's value, the mean and 95 % t-interval over seeds, the training curve's peak and last episodes."""

from __future__ import annotations

import itertools
import json
import math
import re
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from omegaconf import OmegaConf

from hicms.algorithms import ALGORITHMS
from hicms.config import ConfigError
from hicms.experiment import (
    EPISODE_X,
    metric_value,
)
from hicms.paper_results import PAPER_EXPERIMENTS
from hicms.report.jobs import NOT_STARTED, OK, Job
from hicms.stats import mean_ci95

# the training-curve summary of convergence tables: mean training MCR over this share of the last episodes
TAIL_SHARE = 0.1
# unlearning, measured on each seed's training MCR: the peak of its rolling mean over ROLLING_EPISODES
# episodes against the mean of its last LAST_EPISODES; a seed unlearns where the drop exceeds the tolerance
ROLLING_EPISODES = 25
LAST_EPISODES = 50
UNLEARNING_TOLERANCE = 0.015
# Mode 1 before Mode 2 wherever modes are listed
MODE_ORDER = {"common": 0, "burst": 1}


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
    apart as separate series, labelled by the overrides that set them apart. The label of a series is the
    same at every x and panel: a cell alone at its x and panel is labelled by the distinguishing overrides it
    has ("default" where none), so that it joins its series."""
    groups: dict[tuple, list[Cell]] = defaultdict(list)
    for cell in cells:
        groups[(cell.algorithm, hashable(cell.x), hashable(cell.panel))].append(cell)
    distinguishing: dict[Any, frozenset[str]] = defaultdict(frozenset)
    for (algorithm, _, _), group in groups.items():
        finished = [c for c in group if c.runs]  # cells without a result (jobs not started) set nothing apart
        if len(finished) > 1:
            shared = frozenset.intersection(*(c.point for c in finished))
            distinguishing[algorithm] |= frozenset.union(*(c.point for c in finished)) - shared
    for cell in cells:
        if distinguishing.get(cell.algorithm):
            cell.extras = " ".join(sorted(cell.point & distinguishing[cell.algorithm])) or "default"


def hashable(value: Any) -> Any:
    return json.dumps(value, sort_keys=True) if isinstance(value, dict | list) else value


def same_value(a: Any, b: Any) -> bool:
    return hashable(a) == hashable(b)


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
    return sorted(values, key=lambda v: (MODE_ORDER.get(v, len(MODE_ORDER)), natural_key(v)))


def natural_key(value) -> list:
    """A name's sort key with its numbers read as numbers: k2 < k10, intensity=0.25 < intensity=0.5."""
    parts = re.split(r"(\d+(?:\.\d+)?)", str(value))
    return [float(p) if i % 2 else p for i, p in enumerate(parts)]


def cell_places(cells: list[Cell]) -> list[tuple[Any, Any]]:
    """The distinct (panel, x) values of the cells, in order."""
    panels = sort_values({hashable(c.panel) for c in cells})
    xs = sort_values({hashable(c.x) for c in cells})
    ordered = sorted(cells, key=lambda c: (panels.index(hashable(c.panel)), xs.index(hashable(c.x))))
    places: list[tuple[Any, Any]] = []
    for c in ordered:
        if not places or not (same_value(places[-1][0], c.panel) and same_value(places[-1][1], c.x)):
            places.append((c.panel, c.x))
    return places


def series_order(cells: list[Cell]) -> list[str]:
    """Series in the order of hicms.algorithms (HICMS first), then by label."""
    first = {}
    for c in cells:
        rank = ALGORITHMS.index(c.algorithm) if c.algorithm in ALGORITHMS else len(ALGORITHMS)
        first.setdefault(c.series, (rank, c.series))
    return sorted(first, key=lambda s: first[s])
