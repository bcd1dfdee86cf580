"""``python -m hicms.report``: the command line."""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

from hydra.errors import HydraException

from hicms.atomic import write_text
from hicms.cli import report_errors
from hicms.config import ConfigError
from hicms.experiment import (
    experiment_names,
)
from hicms.report.archive import MANIFEST, archive_runs, manifest, pending_table
from hicms.report.build import make_report
from hicms.run_config import writable_folder


@functools.partial(report_errors, prog="python -m hicms.report")
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m hicms.report",
        description="The report of experiment sweeps: PNG plots, markdown and CSV tables, the paper's table "
        "beside ours.",
    )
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
        "--manifest",
        action="store_true",
        help="instead of a report, write RUNS_DIR/MANIFEST.md: each sweep folder's experiment, command line, "
        "finished jobs and the commits that ran them",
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
    if args.manifest:
        out = write_text(Path(args.runs_dir) / MANIFEST, manifest(args.runs_dir))
        print(f"wrote {out}")
        return 0
    if args.archive is not None:
        writable_folder("--archive", args.archive)
        print(f"archived {archive_runs(args.runs_dir, args.archive)} files into {args.archive}")
        return 0
    summary = make_report(args.runs_dir, args.out, args.metric)
    print(f"report: {summary['report']} ({', '.join(summary['experiments'])})")
    for problem in summary["problems"]:
        print(f"incomplete: {problem}")
    return 1 if args.check and summary["problems"] else 0
