"""``python -m hicms.train``: an alias of ``hicms.experiment.train``, where the training app lives (kept for one
release; import from there)."""

from hicms.cli import run_entry_point
from hicms.experiment.train import *  # noqa: F403
from hicms.experiment.train import main

if __name__ == "__main__":
    run_entry_point(main)
