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

Its parts: ``jobs`` (finding job folders, their results and sweep points), ``cells`` (experiments, cells and
their statistics), ``plots``, ``tables`` (per metric, unlearning, the paper's table, the bound), ``build``
(the report folder), ``archive`` (archiving runs, counting what a sweep would still run), ``main`` (the
command line).
"""

from hicms.report.archive import archive_runs, pending_table
from hicms.report.build import make_report
from hicms.report.cells import peak_and_last
from hicms.report.main import main

__all__ = ["archive_runs", "main", "make_report", "peak_and_last", "pending_table"]
