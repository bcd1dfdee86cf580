"""``python -m hicms.experiment``: the job of one sweep point (see hicms.experiment)."""

from __future__ import annotations

import hydra
from omegaconf import DictConfig

from hicms.cli import hydra_task, run_entry_point
from hicms.experiment.job import run_point


@hydra.main(config_path="../../conf", config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    record = run_point(cfg, hc.runtime.output_dir, list(hc.overrides.task))
    mean = record["mean"]
    print(
        f"{record['experiment']} {' '.join(record['overrides'])}: completed {mean['completed']:.1f}, "
        f"MCR {mean['mcr']:.4f} ({record['wall_s']:.0f} s)"
    )


if __name__ == "__main__":
    run_entry_point(main)
