"""Training entry point: a TorchRL collector feeds the A2C learner; episodes are logged, checkpoints saved at
episode boundaries (atomic), ``train.resume=true`` continues an interrupted run, and a final evaluation ends it.

    python -m hicms.train algorithm=hicms scenario=k3 mode=common seed=0
"""

from __future__ import annotations

import math
import time
import warnings
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig
from torchrl.collectors import Collector

from hicms.algorithms import LEARNED, build_agent, check_algorithm, checkpoint_meta
from hicms.checkpoint import load_checkpoint, save_checkpoint
from hicms.config import ConfigError, apply_runtime, integer_key, plan_config
from hicms.env.cms_env import env_from_config
from hicms.evaluate import evaluate, write_json
from hicms.loggers import make_logger
from hicms.network.contact_plan import ContactPlan, build_contact_plan

TRAIN_SEED_STRIDE = 1_000_000  # training episodes of seed s draw missions from seeds s * stride + i


def resolve_run_dir(cfg: Any) -> Path:
    if cfg.train.get("out_dir"):
        return Path(cfg.train.out_dir)
    from hydra.core.hydra_config import HydraConfig

    if HydraConfig.initialized():
        return Path(HydraConfig.get().runtime.output_dir)
    raise ConfigError("train.out_dir=null outside a Hydra app: give train.out_dir=DIR")


def train(cfg: Any, plan: ContactPlan | None = None) -> dict[str, Any]:
    """Train ``cfg.algorithm`` and return a summary (run folder, episodes, timings, final evaluation)."""
    apply_runtime(cfg)
    name = check_algorithm(cfg)
    if name not in LEARNED:
        raise ConfigError(
            f"algorithm={name} is rule-based: there is nothing to train; evaluate it with "
            f"python -m hicms.evaluate algorithm={name}"
        )
    run_dir = resolve_run_dir(cfg)
    run_dir.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(integer_key(cfg, "seed", minimum=0))
    plan = plan if plan is not None else build_contact_plan(plan_config(cfg))
    n_envs = integer_key(cfg, "train.envs", minimum=1)
    env = env_from_config(
        cfg, plan=plan, batch_size=n_envs, seed=integer_key(cfg, "seed", minimum=0) * TRAIN_SEED_STRIDE
    )
    agent = build_agent(cfg, env)
    learner = agent.learner
    meta = checkpoint_meta(cfg, env)
    episodes_total = integer_key(cfg, "train.episodes", minimum=1)
    rounds_total = math.ceil(episodes_total / n_envs)
    slots = plan.n_slots
    minibatch = int(cfg.algorithm.minibatch_slots)

    ckpt_path = run_dir / "checkpoint.pt"
    rounds_done, updates, history, trained_s = 0, 0, [], 0.0
    if cfg.train.resume and ckpt_path.exists():
        payload = load_checkpoint(ckpt_path, meta)
        learner.load_state_dict(payload["model"])
        learner.load_optimizer_state(payload["optimizer"])
        torch.set_rng_state(payload["torch_rng"])
        env.restore_episode_seeds(payload["env_seeds"])
        rounds_done, updates = payload["progress"]["rounds"], payload["progress"]["updates"]
        trained_s = float(payload["progress"].get("train_s", 0.0))  # time of the interrupted session(s)
        history = payload["history"]
    logger = make_logger(cfg, run_dir, exp_name=f"{name}-{cfg.scenario.name}-{cfg.mode.name}-s{cfg.seed}")

    remaining = rounds_total - rounds_done
    started = time.perf_counter()
    if remaining > 0:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            collector = Collector(
                env,
                agent.policy,
                frames_per_batch=minibatch * n_envs,
                total_frames=remaining * slots * n_envs,
            )
        bar = _progress(cfg, rounds_total * n_envs, rounds_done * n_envs)
        for batch in collector:
            logs = learner.update(batch)
            updates += 1
            done = batch["next", "done"][..., 0]
            for b, t in torch.nonzero(done).tolist():
                final = batch["next", "metrics"][b, t]
                episode = len(history)
                history.append(
                    {
                        "episode": episode,
                        "mcr": float(final["mcr"]),
                        "completed": int(final["completed"]),
                        "generated": int(final["generated"]),
                    }
                )
                for key in ("mcr", "completed", "generated"):
                    logger.log_scalar(f"train/episode/{key}", history[-1][key], step=episode)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(mcr=f"{history[-1]['mcr']:.3f}")
            for key, value in logs.items():
                logger.log_scalar(key, value, step=updates)
            if bool(done[:, -1].all()):
                rounds_done += 1
                if (
                    rounds_done % integer_key(cfg, "train.checkpoint_every", minimum=1) == 0
                    or rounds_done == rounds_total
                ):
                    save_checkpoint(
                        {
                            "meta": meta,
                            "model": learner.state_dict(),
                            "optimizer": learner.optimizer_state(),
                            "torch_rng": torch.get_rng_state(),
                            "env_seeds": env.episode_seeds,
                            "progress": {
                                "rounds": rounds_done,
                                "updates": updates,
                                "train_s": trained_s + time.perf_counter() - started,
                            },
                            "history": history,
                        },
                        ckpt_path,
                    )
        collector.shutdown()
        if bar is not None:
            bar.close()
    train_s = trained_s + time.perf_counter() - started  # over all sessions of a resumed run
    result = evaluate(cfg, policy=agent.policy, plan=plan, out=cfg.eval.get("out") or run_dir / "eval.json")
    logger.log_scalar("eval/mcr", result["mean"]["mcr"], step=len(history))
    logger.log_scalar("eval/completed", result["mean"]["completed"], step=len(history))
    summary = {
        "run_dir": str(run_dir),
        "episodes": len(history),
        "updates": updates,
        "train_s": train_s,
        "history": history,
        "eval": result,
    }
    write_json({k: v for k, v in summary.items() if k != "eval"}, run_dir / "train_summary.json")
    if hasattr(logger, "experiment") and hasattr(logger.experiment, "finish"):
        logger.experiment.finish()
    return summary


def _progress(cfg: Any, total: int, done: int):
    if not cfg.train.progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, desc=f"{cfg.algorithm.name} {cfg.scenario.name}", unit="ep")


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
def main(cfg: DictConfig) -> None:
    summary = train(cfg)
    ev = summary["eval"]["mean"]
    print(
        f"trained {summary['episodes']} episodes in {summary['train_s']:.0f} s; evaluation: completed "
        f"{ev['completed']:.1f}, MCR {ev['mcr']:.4f}; run folder {summary['run_dir']}"
    )


if __name__ == "__main__":
    main()
