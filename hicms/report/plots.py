"""One PNG per experiment: mean with error bars and 95 % bands over seeds, training curves where x is the
episode."""

from __future__ import annotations

from pathlib import Path

from hicms.algorithms import ALGORITHMS
from hicms.atomic import atomic_open
from hicms.report.cells import (
    Cell,
    Experiment,
    cell_stat,
    curve_stats,
    hashable,
    same_value,
    series_order,
    sort_values,
)


# ---------------------------------------------------------------------------------------------------- plots
def _color(algorithm: str | None):
    import matplotlib

    palette = matplotlib.colormaps["tab10"].colors
    index = ALGORITHMS.index(algorithm) if algorithm in ALGORITHMS else len(ALGORITHMS)
    return palette[index % len(palette)]


MAX_SERIES_INSIDE = 6
LINE_STYLES = ("-", "--", ":", "-.")


def _series_color(k: int):
    import matplotlib

    palette = matplotlib.colormaps["tab20"].colors
    return palette[k % len(palette)]


def _line_style(algorithm: str | None) -> str:
    return LINE_STYLES[ALGORITHMS.index(algorithm) % len(LINE_STYLES)] if algorithm in ALGORITHMS else "-"


def plot_experiment(exp: Experiment, cells: list[Cell], path: Path, title: str) -> int:
    """One PNG: a row per panel, a column per metric, a line per series with its 95 % band over seeds.
    Returns how many incomplete cells it leaves out."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = sort_values({hashable(c.panel) for c in cells})
    metrics = ["mcr"] if exp.curve else exp.metrics
    # panels side by side when there is one metric, else a row of metrics per panel
    side = len(metrics) == 1
    rows, cols = (1, len(panels)) if side else (len(panels), len(metrics))
    fig, axes = plt.subplots(rows, cols, squeeze=False, figsize=(4.6 * cols, 3.4 * rows))
    xs = sort_values({hashable(c.x) for c in cells})
    categorical = not exp.curve and not all(isinstance(v, int | float) for v in xs)
    left_out = sum(not c.complete for c in cells)
    # past a handful of series an algorithm's colour and four line styles no longer tell them apart: then each
    # series gets its own colour, the algorithm its line style, and the legend goes beside the plots
    many = len(series_order(cells)) > MAX_SERIES_INSIDE
    for row, panel in enumerate(panels):
        for col, metric in enumerate(metrics):
            ax = axes[0][row] if side else axes[row][col]
            for k, series in enumerate(series_order(cells)):
                mine = [c for c in cells if c.series == series and same_value(c.panel, panel) and c.complete]
                if not mine:
                    continue
                if many:
                    color, ls = _series_color(k), _line_style(mine[0].algorithm)
                else:
                    color = _color(mine[0].algorithm)
                    ls = LINE_STYLES[k % len(LINE_STYLES)] if mine[0].extras else "-"
                if exp.curve:
                    mean, ci = curve_stats(mine[0], metric)
                    x = list(range(len(mean)))
                    ax.plot(x, mean, lw=1.2, color=color, ls=ls, label=series)
                else:
                    mine.sort(key=lambda c: xs.index(hashable(c.x)))
                    stats = [cell_stat(c, metric) for c in mine]
                    x = [xs.index(hashable(c.x)) if categorical else c.x for c in mine]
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
    if many:  # every panel's series, some of which only one panel has
        handles = {}
        for ax in axes.flat:
            for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
                handles.setdefault(label, handle)
        order = [s for s in series_order(cells) if s in handles]
        axes[0][-1].legend(
            [handles[s] for s in order],
            order,
            fontsize=8,
            loc="upper left",
            bbox_to_anchor=(1.02, 1.0),
            borderaxespad=0.0,
        )
    elif axes[0][0].get_legend_handles_labels()[0]:  # a plot whose every cell is incomplete has no series
        axes[0][0].legend(fontsize=8)
    note = f" ({left_out} incomplete {'point' if left_out == 1 else 'points'} not drawn)" if left_out else ""
    fig.suptitle(f"{title}{note}", fontsize=10)
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, dpi=120, format="png", **({"bbox_inches": "tight"} if many else {}))
    plt.close(fig)
    return left_out
