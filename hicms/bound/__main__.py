"""``python -m hicms.bound``: the bound of one episode (see hicms.bound)."""

from __future__ import annotations

import resource
import time
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig

from hicms.atomic import write_json
from hicms.bound import episode_bound
from hicms.cli import hydra_task, run_entry_point
from hicms.experiment.spec import BOUND_FILE


@hydra.main(config_path="../../conf", config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    from hicms.env.cms_env import env_for
    from hicms.run_config import check_run, writable_file

    run = check_run(cfg, "bound")
    seed, options = run.root.seed, run.bound
    out = Path(options.out) if options.out else Path(HydraConfig.get().runtime.output_dir) / BOUND_FILE
    writable_file("bound.out", out).unlink(missing_ok=True)
    torch.set_grad_enabled(False)
    t0 = time.perf_counter()
    env = env_for(run.plan, run.env, None, run.root.device, seed, batch_size=1)
    env.reset(seed=seed)
    result: dict[str, Any] = {
        "scenario": run.plan.scenario.name,
        "mode": run.env.mode.name,
        "seed": seed,
        "method": options.method,
    }
    if env.faults is not None:  # the bound of the episode's realized plan (docs/model.md, "Faults")
        result["faults"] = {"name": env.faults.name, "intensity": env.faults.intensity}
    result.update(episode_bound(env, options))
    if options.ilp:
        exact = episode_bound(env, options, integer=True)
        result["ilp"] = {k: exact[k] for k in ("bound_completed", "objective", "status", "solve_s", "n_cols")}
    result["total_s"] = time.perf_counter() - t0
    result["peak_rss_gib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    write_json(result, out)
    print(
        f"{result['scenario']} {result['mode']} seed={seed}: {result['generated']} missions generated, "
        f"upper bound on completed missions {result['bound_completed']:.3f} ({result['status']}; "
        f"{result['solve_s']:.1f} s); written to {out}"
    )
    if options.ilp:
        ilp = result["ilp"]
        print(
            f"exact ILP: optimum {ilp['objective']:.3f}, bound {ilp['bound_completed']:.3f} ({ilp['status']})"
        )


if __name__ == "__main__":
    run_entry_point(main)
