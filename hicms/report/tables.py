"""Markdown and CSV tables: one per metric with the HICMS / baseline ratios, the unlearning table, the
paper's table beside ours, and completed missions as a share of the upper bound."""

from __future__ import annotations

import hashlib
import json
import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from hicms.config import without_unchanging
from hicms.experiment.spec import BOUND_FILE
from hicms.paper_results import PAPER_ALGORITHMS, SCALABILITY
from hicms.report.cells import (
    LAST_EPISODES,
    MODE_ORDER,
    ROLLING_EPISODES,
    TAIL_SHARE,
    UNLEARNING_TOLERANCE,
    Cell,
    Experiment,
    Stat,
    cell_places,
    cell_stat,
    fmt,
    has_metric,
    natural_key,
    peak_and_last,
    recorded_anywhere,
    same_value,
    series_order,
    sort_values,
)
from hicms.report.jobs import NOT_PROBLEM, find_files, override_key, read_yaml
from hicms.stats import mean_ci95

# the series every ratio table divides by the others: the paper claims HICMS over each baseline
HICMS_SERIES = "hicms"


# ---------------------------------------------------------------------------------------------------- tables
def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def stat_row(cell: Cell, metric: str, stat: Stat) -> dict[str, Any]:
    """One cell's value of one metric as a CSV row."""
    return {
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
    }


def experiment_tables(
    exp: Experiment, cells: list[Cell], extra_metrics: tuple[str, ...] = ()
) -> tuple[str, list[dict[str, Any]]]:
    """Markdown (one table per metric: rows panel and x, columns series) and CSV rows of every cell; the
    experiment's metrics, then each of ``extra_metrics`` that some cell recorded."""
    series = series_order(cells)
    places = cell_places(cells)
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
                    (c for c in cells if c.series == s and same_value(c.panel, panel) and same_value(c.x, x)),
                    None,
                )
                # an extra metric may be missing where the scenario lacks its domain; the experiment's own
                # metrics every job records (hicms.experiment.experiment_config checks their domains)
                if cell is None or (metric in extra and not has_metric(cell, metric)):
                    line.append("")
                    continue
                stat = cell_stat(cell, metric)
                line.append(stat.text())
                means[-1][s] = stat.mean
                rows.append({"experiment": exp.name, **stat_row(cell, metric, stat)})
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
    has_x = any(c.x is not None for c in learned)  # a training-curve experiment has none
    order = {p: i for i, p in enumerate(cell_places(learned))}
    series = {s: i for i, s in enumerate(series_order(learned))}
    body, rows = [], []
    for cell in sorted(learned, key=lambda c: (order[(c.panel, c.x)], series[c.series])):
        curves = {s: [h["mcr"] for h in j.result.get("history") or []] for s, j in sorted(cell.runs.items())}
        per_seed = {s: peak_and_last(h) for s, h in curves.items() if h}
        drops = [peak - last for peak, last in per_seed.values()]
        peak, last = cell_stat(cell, "train_peak"), cell_stat(cell, "train_last50")
        unlearning = sum(d > UNLEARNING_TOLERANCE for d in drops)
        place = ([str(cell.panel)] if has_panel else []) + ([str(cell.x)] if has_x else [])
        body.append(
            [*place, cell.series, peak.text(), last.text(), f"{max(drops):.4f}", f"{unlearning}/{len(drops)}"]
        )
        for metric, stat in (("train_peak", peak), ("train_last50", last)):
            rows.append(
                {**stat_row(cell, metric, stat), "max_drop": max(drops), "unlearning_seeds": unlearning}
            )
    head = (
        (["panel"] if has_panel else [])
        + (["x"] if has_x else [])
        + [
            "series",
            f"peak of {ROLLING_EPISODES}-episode mean",
            f"last {LAST_EPISODES} episodes",
            "largest seed drop",
            f"seeds dropping > {UNLEARNING_TOLERANCE}",
        ]
    )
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
    series = series_order(cells)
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
    problem: str  # what identifies the problem instance (``problem_key``)
    label: str  # its overrides, for the table


# the configuration sections that define the problem a bound is computed for (not the algorithm or budgets)
PROBLEM_SECTIONS = ("scenario", "ground", "time", "geometry", "links", "sgl", "missions", "mode", "resources")


def problem_of(overrides) -> str:
    """The overrides that change the problem instance (not the algorithm, seed, scenario, mode, budgets)."""
    return " ".join(sorted(o for o in overrides if not NOT_PROBLEM.match(override_key(o))))


def problem_key(folder: Path | None, overrides) -> str:
    """The problem a job or a bound run solves: a digest of its saved config's problem sections (and its
    fault model when one can fault), so that a job whose experiment file sets ``faults: heavy`` meets the
    bound run that says so on its command line; the overrides where no config was saved."""
    config = folder / ".hydra" / "config.yaml" if folder is not None else None
    if config is None or not config.is_file():
        return problem_of(overrides)
    try:
        cfg = read_yaml(config) or {}
        node = without_unchanging({k: cfg[k] for k in (*PROBLEM_SECTIONS, "faults") if k in cfg})
    except Exception:  # an unreadable config: the overrides still say the problem
        return problem_of(overrides)
    return "config " + hashlib.sha256(json.dumps(node, sort_keys=True, default=str).encode()).hexdigest()[:16]


def gather_bounds(root: Path) -> list[Bound]:
    bounds = []
    for path in find_files(root, BOUND_FILE)[BOUND_FILE]:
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
                    problem_key(path.parent, overrides),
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
            key = (res["scenario"], res["mode"], problem_key(job.folder, job.overrides))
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
    series = series_order(exp.cells)
    scenarios = sort_values({k[0] for k in percents})
    head = ["scenario", "mode", "problem overrides", "mean bound"] + series
    body, rows = [], []

    def order(key: tuple) -> tuple:
        """Scenario, mode, then the problem's overrides naturally (faults.intensity=0.25 before 0.5)."""
        label = next(b.label for b in bounds if (b.scenario, b.mode, b.problem) == key)
        return scenarios.index(key[0]), MODE_ORDER.get(key[1], 2), natural_key(label), key[2]

    for key in sorted(percents, key=order):
        same = [b for b in bounds if (b.scenario, b.mode, b.problem) == key]
        label = same[0].label
        line = [key[0], key[1], label or "—", fmt(sum(b.completed for b in same) / len(same))]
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
                    "problem": label,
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
