"""The report folder: report.md, the PNGs and CSVs of every experiment, and the list of incomplete runs."""

from __future__ import annotations

import csv
from collections import defaultdict
from pathlib import Path
from typing import Any

from hicms.atomic import atomic_open, write_text
from hicms.config import ConfigError
from hicms.experiment import (
    code_commit,
)
from hicms.report.cells import Cell, Experiment, build_experiments, recorded_anywhere
from hicms.report.jobs import gather, runs_root
from hicms.report.plots import plot_experiment
from hicms.report.tables import (
    bound_table,
    experiment_tables,
    gather_bounds,
    learning_table,
    paper_comparison,
)
from hicms.run_config import writable_folder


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


def make_report(
    runs_dir: str | Path, out: str | Path | None = None, metrics: tuple[str, ...] | list[str] = ()
) -> dict[str, Any]:
    """Write report.md, one PNG per plot and CSV tables into ``out``; returns the files and the problems.
    ``metrics`` adds tables of evaluation-episode fields beyond each experiment's own ``experiment.metrics``
    (such as ``per_domain.D2.completed``) wherever the runs recorded them."""
    root = runs_root(runs_dir)
    experiments = build_experiments(gather(root))
    if not experiments:  # a mistyped folder must not pass for an empty evaluation
        raise ConfigError(
            f"RUNS_DIR={str(runs_dir)!r}: no job or sweep folder of python -m hicms.experiment under it"
        )
    out = writable_folder("--out", out if out is not None else root / "report")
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
