"""Evaluation: any algorithm on any scenario and mode, several seeded episodes, JSON with means and 95 % CIs.

    python -m hicms.evaluate algorithm=hicms scenario=k3 mode=common seed=0 eval.episodes=5 \
        checkpoint=outputs/main/hicms/checkpoint.pt eval.out=results.json
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig
from torchrl.envs.utils import ExplorationType, set_exploration_type

from hicms.algorithms import LEARNED, build_agent, check_algorithm, checkpoint_meta
from hicms.checkpoint import CheckpointError, load_checkpoint
from hicms.config import ConfigError, apply_runtime, integer_key
from hicms.env.cms_env import CmsEnv, env_from_config
from hicms.network.contact_plan import ContactPlan
from hicms.stats import mean_ci95

EPISODE_FIELDS = ("generated", "completed", "completed_common", "completed_burst", "expired", "dropped")


def make_eval_env(cfg: Any, plan: ContactPlan | None = None) -> CmsEnv:
    episodes = integer_key(cfg, "eval.episodes", minimum=1)
    return env_from_config(cfg, plan=plan, batch_size=episodes, seed=integer_key(cfg, "eval.seed", minimum=0))


def run_episodes(
    env: CmsEnv, policy, deterministic: bool, on_decision=None, seed: int | None = None
) -> dict[str, Any]:
    """One episode per batch entry; per-episode results and their means and 95 % intervals.
    ``on_decision(td)``, if given, sees every slot's decisions before the env applies them (hicms.diagnose);
    ``seed``, if given, seeds torch's generator first, so that sampled actions repeat run to run."""
    if seed is not None:
        torch.manual_seed(seed)
    exploration = ExplorationType.DETERMINISTIC if deterministic else ExplorationType.RANDOM
    with torch.no_grad(), set_exploration_type(exploration):
        td = env.reset()
        seeds = env.episode_seeds
        for _ in range(env.plan.n_slots):
            td = policy(td)
            if on_decision is not None:
                on_decision(td)
            td = env.step(td)["next"]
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
        episodes.append(row)
    summary = {"mean": {}, "ci95": {}}
    for field in EPISODE_FIELDS + ("stored_end", "mcr"):
        mean, ci = mean_ci95([float(e[field]) for e in episodes])
        summary["mean"][field], summary["ci95"][field] = mean, ci
    return {"episodes": episodes, **summary}


def load_policy(cfg: Any, env: CmsEnv):
    """The policy of ``cfg.algorithm`` on ``env``: a rule, or a learned one from ``cfg.checkpoint``."""
    name = check_algorithm(cfg)
    agent = build_agent(cfg, env)
    if name in LEARNED:
        if cfg.get("checkpoint") is None:
            raise ConfigError(
                f"algorithm={name} is learned: evaluation needs checkpoint=PATH "
                "(a checkpoint.pt written by hicms.train)"
            )
        payload = load_checkpoint(cfg.checkpoint, checkpoint_meta(cfg, env))
        try:
            agent.learner.load_state_dict(payload["model"])
        except RuntimeError as err:
            raise CheckpointError(
                f"checkpoint={cfg.checkpoint!r}: weights do not fit this model ({err})"
            ) from err
    return agent.policy


def evaluate(
    cfg: Any, policy=None, plan: ContactPlan | None = None, out: str | Path | None = None
) -> dict[str, Any]:
    """Evaluate ``cfg.algorithm`` (its checkpoint for learned ones, unless ``policy`` is given)."""
    apply_runtime(cfg)
    name = check_algorithm(cfg)
    env = make_eval_env(cfg, plan)
    # a standalone evaluation seeds its sampling with eval.seed; one that ends a training (``policy`` given)
    # goes on from the training's generator, which the training seed already fixes
    seed = None
    if policy is None:
        policy = load_policy(cfg, env)
        seed = integer_key(cfg, "eval.seed", minimum=0)
    result = {
        "algorithm": name,
        "scenario": cfg.scenario.name,
        "mode": cfg.mode.name,
        "seed": integer_key(cfg, "seed", minimum=0),
        **run_episodes(env, policy, bool(cfg.eval.deterministic), seed=seed),
    }
    target = out if out is not None else cfg.eval.get("out")
    if target is not None:
        write_json(result, target)
    return result


def write_json(obj: Any, path: str | Path) -> None:
    """Atomic JSON write."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(obj, indent=2))
    os.replace(tmp, path)


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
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
    main()
