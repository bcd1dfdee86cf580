"""Where a policy sends missions: action shares per group and stage, and how often CSs use an IDL.

Runs the evaluation episodes of ``python -m hicms.evaluate`` (same draws, same sampling) and counts, per
decision stage, the share of each kind of action (downlink, ISL, IDL, hold, and for the TMS: own domain, IDL,
hold), and for CSs with an IDL feasible, the share that took it with and without a station in view. This is
how docs/RESULTS.md shows that HICMS's TMS stops using IDLs while ICMS keeps using them.

    python -m hicms.diagnose algorithm=hicms checkpoint=outputs/main/hicms/checkpoint.pt eval.episodes=2 \
        eval.out=diagnosis.json
"""

from __future__ import annotations

from typing import Any

import hydra
import torch
from omegaconf import DictConfig

from hicms.atomic import write_json
from hicms.cli import hydra_task, run_entry_point
from hicms.config import CONF_DIR
from hicms.env.cms_env import CmsEnv
from hicms.env.layout import GROUPS
from hicms.env.structures import BMS_ACTIONS
from hicms.experiment.evaluate import VIEWS, load_policy, make_eval_env, run_episodes
from hicms.run_config import RunConfig, apply_runtime, check_run, writable_file


def action_kinds(env: CmsEnv, group: str, name: str) -> list[str]:
    """The kind of every action index of one stage."""
    a = env.n_aux
    if name == "tms_action":
        return ["own domain"] + ["IDL"] * a + ["hold"]
    if group == "cs" and env.structure == "flat":
        return ["downlink"] + ["ISL"] * 4 + ["IDL"] * a + ["hold"]
    return ["downlink"] + ["ISL"] * (BMS_ACTIONS - 2) + ["hold"]


def diagnose(cfg: Any, run: RunConfig | None = None) -> dict[str, Any]:
    run = run if run is not None else check_run(cfg, "diagnose")
    apply_runtime(run)
    env = make_eval_env(run)
    policy, record = load_policy(cfg, env, run)
    stages = [(g, "action") for g in GROUPS]
    if env.structure == "hierarchical":
        stages.append(("cs", "tms_action"))
    counts = {key: torch.zeros(len(action_kinds(env, *key)), dtype=torch.long) for key in stages}

    def count(td) -> None:
        for key in stages:
            counts[key] += torch.bincount(td[key].flatten().cpu(), minlength=len(counts[key]))

    result = run_episodes(
        env,
        policy,
        run.eval.deterministic,
        on_decision=count,
        seed=run.eval.seed,
    )
    shares = {}
    for (group, name), count in counts.items():
        kinds = action_kinds(env, group, name)
        total = max(int(count.sum()), 1)
        by_kind: dict[str, float] = {}
        for kind, c in zip(kinds, count.tolist(), strict=True):
            by_kind[kind] = by_kind.get(kind, 0.0) + c / total
        stage = (
            "tms"
            if name == "tms_action"
            else ("flat" if env.structure == "flat" and group == "cs" else "bms")
        )
        shares[f"{group}/{stage}"] = by_kind
    episodes = result["episodes"]
    idl_use = None
    if episodes and episodes[0]["cs_idl_use"] is not None:  # summed over the episodes
        idl_use = {}
        for view in VIEWS:
            decisions = sum(e["cs_idl_use"][view]["decisions"] for e in episodes)
            idl = sum(e["cs_idl_use"][view]["idl"] for e in episodes)
            idl_use[view] = {"idl_share": idl / max(decisions, 1), "decisions": decisions}
    return {
        "algorithm": run.algorithm.name,
        "scenario": run.plan.scenario.name,
        "mode": run.env.mode.name,
        **record,
        "episodes": len(episodes),
        "completed": [e["completed"] for e in episodes],
        "mcr": [e["mcr"] for e in episodes],
        "action_shares": shares,
        "cs_idl_use_when_feasible": idl_use,
    }


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    if cfg.checkpoint is not None:
        cfg.checkpoint = hydra.utils.to_absolute_path(cfg.checkpoint)
    out = None
    if cfg.eval.out is not None:
        out = writable_file("eval.out", hydra.utils.to_absolute_path(cfg.eval.out))
        out.unlink(missing_ok=True)
    result = diagnose(cfg)
    print(
        f"{result['algorithm']} on {result['scenario']} ({result['mode']}), {result['episodes']} episodes, "
        f"completed {result['completed']}"
    )
    for stage, shares in result["action_shares"].items():
        print(f"  {stage:9s} " + ", ".join(f"{k} {v:.3f}" for k, v in shares.items()))
    if result["cs_idl_use_when_feasible"] is not None:
        for view, row in result["cs_idl_use_when_feasible"].items():
            print(
                f"  CS takes an IDL when one is feasible, {view.replace('_', ' ')}: {row['idl_share']:.3f} "
                f"of {row['decisions']} decisions"
            )
    if out is not None:
        write_json(result, out)
        print(f"wrote {out}")


if __name__ == "__main__":
    run_entry_point(main)
