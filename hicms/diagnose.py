"""``python -m hicms.diagnose``: an alias of ``hicms.experiment.diagnose``, where the action-share diagnosis lives (kept for one
release; import from there)."""

from hicms.cli import run_entry_point
from hicms.experiment.diagnose import *  # noqa: F403
from hicms.experiment.diagnose import main

if __name__ == "__main__":
    run_entry_point(main)
