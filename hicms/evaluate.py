"""``python -m hicms.evaluate``: an alias of ``hicms.experiment.evaluate``, where the evaluation app lives (kept for one
release; import from there)."""

from hicms.cli import run_entry_point
from hicms.experiment.evaluate import *  # noqa: F403
from hicms.experiment.evaluate import main

if __name__ == "__main__":
    run_entry_point(main)
