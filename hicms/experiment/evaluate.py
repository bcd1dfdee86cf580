"""Evaluation: any algorithm on any scenario and mode, several seeded episodes, JSON with means and 95 % CIs.

    python -m hicms.evaluate algorithm=hicms scenario=k3 mode=common seed=0 eval.episodes=5 \
        checkpoint=outputs/main/hicms/checkpoint.pt eval.out=results.json
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig
from torchrl.envs.utils import ExplorationType, set_exploration_type

from hicms.algorithms import agent_for
from hicms.atomic import write_json
from hicms.checkpoint import CheckpointError, check_evaluation, load_checkpoint, run_identity
from hicms.cli import hydra_task, run_entry_point
from hicms.config import CONF_DIR
from hicms.env import structures
from hicms.env.cms_env import CmsEnv, env_for
from hicms.missions import EPISODE_FIELDS
from hicms.network.contact_plan import ContactPlan
from hicms.run_config import RunConfig, apply_runtime, check_run, writable_file
from hicms.stats import mean_ci95

# CS decisions with an IDL feasible, by whether a station was in view (the TMS unlearning diagnosis)
VIEWS = ("no_station_in_view", "station_in_view")


def make_eval_env(run: RunConfig, plan: ContactPlan | None = None) -> CmsEnv:
    """One scenario per evaluation episode, the first drawing seed ``eval.seed``."""
    return env_for(run.plan, run.env, plan, run.root.device, run.eval.seed, batch_size=run.eval.episodes)


def cs_idl_choice(env: CmsEnv, td) -> torch.Tensor | None:
    """[B, n_cs] bool: the CS sends over an IDL this slot (None where the structure has no IDL)."""
    a = env.n_aux
    if env.structure == "hierarchical":
        tms = td["cs", "tms_action"]
        return (tms >= 1) & (tms <= a)
    if env.structure == "flat":
        act = td["cs", "action"]
        own = structures.OWN_DOMAIN_CHOICES
        return (act >= own) & (act < own + a)
    return None


def count_idl_use(env: CmsEnv, td, counts: torch.Tensor) -> None:
    """Add this slot's CS decisions to ``counts`` [B, 2 views, 2]: per episode, per ``VIEWS`` entry, the
    decisions with an IDL feasible and those of them that took one."""
    took = cs_idl_choice(env, td)
    if took is None:
        return
    slot = env.state["t"].clamp(max=env.plan.n_slots - 1)
    feasible = env.tables.feasible[slot][:, env.group_index["cs"]]  # [B, n_cs, L + 2]
    idl_ok = structures.idl_columns(feasible, env.n_aux).any(-1)
    for v, in_view in enumerate((False, True)):
        eligible = idl_ok & (feasible[..., 0] == in_view)
        counts[:, v, 0] += eligible.sum(1)
        counts[:, v, 1] += (eligible & took).sum(1)


def run_episodes(
    env: CmsEnv, policy, deterministic: bool, on_decision=None, seed: int | None = None
) -> dict[str, Any]:
    """One episode per batch entry; per-episode results and their means and 95 % intervals.
    ``on_decision(td)``, if given, sees every slot's decisions before the env applies them (hicms.diagnose);
    ``seed``, if given, seeds torch's generator first, so that sampled actions repeat run to run. Each
    episode also records its CSs' IDL use (``cs_idl_use``: per ``VIEWS`` entry the decisions with an IDL
    feasible, those that took one and their share; None where the structure has no IDL)."""
    if seed is not None:
        torch.manual_seed(seed)
    exploration = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    idl = torch.zeros(env.batch_size[0], len(VIEWS), 2, dtype=torch.long, device=env.device)
    with torch.no_grad(), set_exploration_type(exploration):
        td = env.reset()
        seeds = env.episode_seeds
        for _ in range(env.plan.n_slots):
            td = policy(td)
            count_idl_use(env, td, idl)
            if on_decision is not None:
                on_decision(td)
            td = env.step(td)["next"]
    has_idl = env.structure in ("hierarchical", "flat")
    metrics = td["metrics"]
    names = env.plan.domain_names
    episodes = []
    for b in range(env.batch_size[0]):
        row = {"seed": int(seeds[b])}
        row.update({f: int(metrics[f][b]) for f in EPISODE_FIELDS})
        row["stored_end"] = int(metrics["stored"][b])
        row["mcr"] = float(metrics["mcr"][b])
        row["per_domain"] = {
            name: {
                "generated": int(metrics["generated_by_origin"][b, k]),
                "completed": int(metrics["completed_by_origin"][b, k]),
                "delivered": int(metrics["completed_by_deliverer"][b, k]),
                "cm_share_of_delivered": float(metrics["cm_share_by_deliverer"][b, k]),
            }
            for k, name in enumerate(names)
        }
        row["cs_idl_use"] = (
            {
                view: {
                    "decisions": int(idl[b, v, 0]),
                    "idl": int(idl[b, v, 1]),
                    "idl_share": int(idl[b, v, 1]) / max(int(idl[b, v, 0]), 1),
                }
                for v, view in enumerate(VIEWS)
            }
            if has_idl
            else None
        )
        episodes.append(row)
    summary = {"mean": {}, "ci95": {}}
    for field in EPISODE_FIELDS + ("stored_end", "mcr"):
        mean, ci = mean_ci95([float(e[field]) for e in episodes])
        summary["mean"][field], summary["ci95"][field] = mean, ci
    return {"episodes": episodes, **summary}


def load_policy(cfg: Any, env: CmsEnv, run: RunConfig) -> tuple[Any, dict[str, Any]]:
    """The policy of ``cfg.algorithm`` on ``env`` (a rule, or a learned one from ``cfg.checkpoint``, which
    must come from a training of this configuration, but for the sections ``eval.allow_changed`` names), and
    what it records of the checkpoint (its path, the episodes it trained, every allowed change)."""
    agent = agent_for(run.algorithm, env, run.root.seed)
    if not run.algorithm.learned:
        return agent.policy, {}
    path = run.root.checkpoint
    payload = load_checkpoint(path)
    changed = check_evaluation(payload, run_identity(cfg), path, run.eval.allow_changed)
    try:
        agent.learner.load_state_dict(payload["model"])
    except RuntimeError as err:
        raise CheckpointError(f"checkpoint={path!r}: weights do not fit this model ({err})") from err
    record = {"checkpoint": str(path), "trained_episodes": len(payload["history"])}
    if changed:
        record["changed_from_training"] = changed
    return agent.policy, record


def evaluate(
    cfg: Any,
    policy=None,
    plan: ContactPlan | None = None,
    out: str | Path | None = None,
    run: RunConfig | None = None,
) -> dict[str, Any]:
    """Evaluate ``cfg.algorithm`` (its checkpoint for learned ones, unless ``policy`` is given). The output
    file is checked before and removed while the episodes run, so a failed evaluation leaves no older result
    in its place."""
    run = run if run is not None else check_run(cfg, "evaluate" if policy is None else "train")
    apply_runtime(run)
    target = out if out is not None else run.eval.out
    if target is not None:
        writable_file("eval.out", target).unlink(missing_ok=True)
    env = make_eval_env(run, plan)
    # a standalone evaluation seeds its sampling with eval.seed; one that ends a training (``policy`` given)
    # goes on from the training's generator, which the training seed already fixes
    seed, record = None, {}
    if policy is None:
        policy, record = load_policy(cfg, env, run)
        seed = run.eval.seed
    result = {
        "algorithm": run.algorithm.name,
        "scenario": run.plan.scenario.name,
        "mode": run.env.mode.name,
        "seed": run.root.seed,
        **record,
        **run_episodes(env, policy, run.eval.deterministic, seed=seed),
    }
    if target is not None:
        write_json(result, target)
    return result


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    if cfg.eval.out is not None:
        cfg.eval.out = hydra.utils.to_absolute_path(cfg.eval.out)
    if cfg.checkpoint is not None:
        cfg.checkpoint = hydra.utils.to_absolute_path(cfg.checkpoint)
    result = evaluate(cfg)
    mean, ci = result["mean"], result["ci95"]
    print(
        f"{result['algorithm']} on {result['scenario']} ({result['mode']}), {len(result['episodes'])} episodes: "
        f"completed {mean['completed']:.1f} +- {ci['completed'] or 0:.1f}, MCR {mean['mcr']:.4f}"
    )
    if cfg.eval.out is not None:
        print(f"wrote {cfg.eval.out}")


if __name__ == "__main__":
    run_entry_point(main)
