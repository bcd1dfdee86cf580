"""``python -m hicms.run``: an alias of ``hicms.experiment.run``, where make run's main job lives (kept for one
release; import from there)."""

from hicms.cli import run_entry_point
from hicms.experiment.run import *  # noqa: F403
from hicms.experiment.run import main

if __name__ == "__main__":
    run_entry_point(main)
