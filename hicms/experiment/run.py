"""``make run``: the main job on the embedded default scenario (K = 3, Mode 1).

Trains HICMS (resuming its checkpoint if one is there), evaluates it beside the rule-based baselines (and IDMS/ICMS
where their checkpoints exist under the same folder), prints the comparison table and says where everything is.

    python -m hicms.run [any overrides, e.g. scenario=k2 train.episodes=100]
"""

from __future__ import annotations

import copy
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from hicms.algorithms import RULE_BASED
from hicms.atomic import atomic_open, write_json, write_text
from hicms.checkpoint import CheckpointError
from hicms.cli import hydra_task, run_entry_point
from hicms.config import CONF_DIR, compose
from hicms.experiment.evaluate import evaluate
from hicms.experiment.train import train
from hicms.network.contact_plan import build_contact_plan
from hicms.run_config import RunConfig, check_run, writable_folder

BASELINES_LEARNED = ("idms", "icms")
# the rule-based schedulers of the table: cgr_station, which knows the stations' state, equals CGR without faults
PAPER_RULES = tuple(name for name in RULE_BASED if name != "cgr_station")


def with_algorithm(name: str, overrides: list[str], config_dir: str | None) -> DictConfig:
    """The run's configuration (its command line's ``overrides`` and ``--config-dir``) with another algorithm
    group selected."""
    return compose([f"algorithm={name}", *overrides], config_dir=config_dir)


def user_config_dir() -> str | None:
    """The folder ``--config-dir`` added to this Hydra app's search path, if any."""
    from hydra.core.hydra_config import HydraConfig

    if not HydraConfig.initialized():
        return None
    sources = HydraConfig.get().runtime.config_sources
    return next((s.path.removeprefix("file://") for s in sources if s.provider == "command-line"), None)


def own_run(cfg: DictConfig, out_root: Path) -> DictConfig:
    """The run's configuration as ``make run`` trains it: into ``out_root/ALGORITHM``, resuming there."""
    cfg = copy.deepcopy(cfg)
    OmegaConf.set_struct(cfg, False)
    cfg.train.out_dir = str(out_root / cfg.algorithm.name)
    cfg.train.resume = True
    return cfg


def main_job(
    cfg: DictConfig, run: RunConfig, out_root: Path, extra: list[str], config_dir: str | None = None
) -> tuple[list[dict], dict]:
    """Train ``cfg`` (``own_run``'s, checked as ``run``) and evaluate it beside the other algorithms on its
    scenario, whose plan is built once."""
    plan = build_contact_plan(run.plan)
    summary = train(cfg, plan=plan, run=run)
    rows = [summary["eval"]]
    for name in BASELINES_LEARNED:
        ckpt = out_root / name / "checkpoint.pt"
        if ckpt.exists():
            other = with_algorithm(name, [*extra, f"checkpoint={ckpt}"], config_dir)
            try:
                rows.append(evaluate(other, plan=plan, out=out_root / name / "eval.json"))
            except CheckpointError as err:  # another run's policy is left out of this run's table
                print(f"{name} left out of the table: {err}")
    for name in PAPER_RULES:
        other = with_algorithm(name, extra, config_dir)
        rows.append(evaluate(other, plan=plan, out=out_root / name / "eval.json"))
    return rows, summary


def table(rows: list[dict]) -> str:
    lines = [
        "| algorithm | completed (mean +- 95% CI) | common | burst | MCR | expired | dropped |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m, ci = r["mean"], r["ci95"]
        half = f" +- {ci['completed']:.0f}" if ci["completed"] is not None else ""
        lines.append(
            f"| {r['algorithm']} | {m['completed']:.0f}{half} | {m['completed_common']:.0f} | "
            f"{m['completed_burst']:.0f} | {m['mcr']:.4f} | {m['expired']:.0f} | {m['dropped']:.0f} |"
        )
    return "\n".join(lines)


def plot_training(history: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([h["episode"] for h in history], [h["mcr"] for h in history], lw=0.8)
    ax.set_xlabel("training episode")
    ax.set_ylabel("MCR")
    ax.set_title("HICMS training (MCR per episode)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, dpi=120, format="png")
    plt.close(fig)


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    out_root = Path(hydra.utils.to_absolute_path("outputs/main"))
    cfg = own_run(cfg, out_root)
    run = check_run(cfg, "run")
    # the other algorithms' rows take the run's scenario and settings, not HICMS's own algorithm settings
    own = ("algorithm=", "algorithm.", "+algorithm.", "++algorithm.", "train.out_dir=")
    extra = [o for o in HydraConfig.get().overrides.task if not o.startswith(own)]
    writable_folder("outputs/main", out_root)
    for name in ("summary.md", "summary.json"):
        (out_root / name).unlink(missing_ok=True)
    rows, summary = main_job(cfg, run, out_root, extra, user_config_dir())
    text = table(rows)
    write_text(
        out_root / "summary.md",
        f"# make run: {run.plan.scenario.name}, mode {run.env.mode.name}, seed {run.root.seed}, "
        f"{run.eval.episodes} evaluation episodes\n\n{text}\n",
    )
    write_json(rows, out_root / "summary.json")
    plot = out_root / "hicms_training_mcr.png"
    if summary["history"]:
        plot_training(summary["history"], plot)
    print()
    print(text)
    print()
    print(f"run folder:  {out_root / run.algorithm.name}  (checkpoint.pt, eval.json, train_summary.json)")
    print(f"logs:        {out_root / run.algorithm.name / 'logs'}")
    print(f"plot:        {plot}")
    print(f"table:       {out_root / 'summary.md'}")


if __name__ == "__main__":
    run_entry_point(main)
