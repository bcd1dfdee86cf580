"""``python -m hicms.export``: a scenario's contact plan as files (any scenario, any Hydra override)::

    python -m hicms.export scenario=k3 export.dir=outputs/k3

writes ``contact_plan.npz``, ``contact_plan.txt`` and, last, ``manifest.json`` into ``export.dir`` (resolved
against the directory the command was started from); nothing else is written. The formats and the Python API:
``hicms.network.export``, docs/contact_plan.md.
"""

from __future__ import annotations

import logging
import sys

import hydra
from omegaconf import DictConfig

from hicms.cli import hydra_task, run_entry_point
from hicms.network.contact_plan import build_contact_plan
from hicms.network.export import export_plan
from hicms.run_config import apply_runtime, check_run, writable_folder

log = logging.getLogger(__name__)


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    run = check_run(cfg, "export")
    apply_runtime(run)
    directory = writable_folder("export.dir", hydra.utils.to_absolute_path(run.export.dir))
    plan = build_contact_plan(run.plan, device=run.root.device).to("cpu")
    npz, txt, manifest = export_plan(plan, directory, cfg.scenario.name)
    log.info(
        "%s: %d satellites, %d stations, %d links, %d slots of %g s",
        cfg.scenario.name,
        plan.n_sats,
        plan.n_stations,
        plan.topology.edges.shape[0],
        plan.n_slots,
        plan.slot_s,
    )
    log.info("wrote %s, %s and %s", npz, txt, manifest)


# Hydra's run folder is the starting directory (it exists) and Hydra writes nothing there (no .hydra/ record,
# the log on stdout), so export.dir meets hicms.run_config's checks first; an explicit override on the command line
# wins.
HYDRA_DEFAULTS = ("hydra.run.dir=.", "hydra.output_subdir=null", "hydra/job_logging=stdout")


def with_hydra_defaults(argv: list[str]) -> list[str]:
    given = {arg.lstrip("+~").split("=", 1)[0] for arg in argv[1:]}
    return argv[:1] + [d for d in HYDRA_DEFAULTS if d.split("=", 1)[0] not in given] + argv[1:]


if __name__ == "__main__":
    sys.argv = with_hydra_defaults(sys.argv)
    run_entry_point(main)
