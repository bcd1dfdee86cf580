"""Training entry point: a TorchRL collector feeds the A2C learner; episodes are logged, checkpoints saved at
episode boundaries (atomic), ``train.resume=true`` continues an interrupted run, and a final evaluation ends it.

    python -m hicms.train algorithm=hicms scenario=k3 mode=common seed=0
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictSequential
from torchrl.collectors import Collector

from hicms.algorithms import agent_for
from hicms.algorithms.imitation import ExpertLabels, make_expert
from hicms.atomic import remove_stale_temps, write_json
from hicms.checkpoint import CheckpointError, check_resume, load_checkpoint, run_identity, save_checkpoint
from hicms.cli import hydra_task, run_entry_point
from hicms.config import CONF_DIR, ConfigError
from hicms.env.cms_env import env_for
from hicms.experiment.evaluate import evaluate
from hicms.loggers import RunLog, csv_scalar_dir, make_logger, trim_csv_logs
from hicms.network.contact_plan import ContactPlan, build_contact_plan
from hicms.run_config import RunConfig, apply_runtime, check_run, writable_file, writable_folder

TRAIN_SEED_STRIDE = 1_000_000  # training episodes of seed s draw missions from seeds s * stride + i
CHECKPOINT = "checkpoint.pt"
# what a training writes beside its checkpoint; removed before it starts, so none is left from an earlier run
RESULTS = ("eval.json", "train_summary.json")


def resolve_run_dir(run: RunConfig) -> Path:
    if run.train.out_dir:
        return Path(run.train.out_dir)
    from hydra.core.hydra_config import HydraConfig

    if HydraConfig.initialized():
        return Path(HydraConfig.get().runtime.output_dir)
    raise ConfigError("train.out_dir=null outside a Hydra app: give train.out_dir=DIR")


def prepare_run_dir(cfg: Any, run: RunConfig) -> tuple[Path, dict[str, Any] | None]:
    """The run folder, checked writable and cleared of what an earlier or interrupted run left there, and the
    checkpoint to resume (None to start afresh). A folder holding another run's checkpoint is refused."""
    run_dir = writable_folder("train.out_dir", resolve_run_dir(run))
    eval_out = run.eval.out
    if eval_out is not None:
        writable_file("eval.out", eval_out)
        if Path(eval_out).resolve() == (run_dir / "train_summary.json").resolve():
            raise ConfigError(f"eval.out={eval_out!r}: is the run's train_summary.json; give another file")
    ckpt = run_dir / CHECKPOINT
    payload = None
    if ckpt.exists():
        if not run.train.resume:
            raise CheckpointError(
                f"train.out_dir={str(run_dir)!r} holds the checkpoint of an earlier run: continue it with "
                "train.resume=true, or train into another folder"
            )
        payload = load_checkpoint(ckpt)
        check_resume(payload, run_identity(cfg), ckpt)
        logged = payload["meta"].get("logger")
        if logged != run.logger.backend:
            raise CheckpointError(
                f"logger={run.logger.backend}: the run at {str(run_dir)!r} logged to {logged}; resume it with "
                f"logger={logged}, so that its logs stay one series"
            )
    elif run.train.resume:
        print(f"train.resume=true: no checkpoint in {run_dir}, a new run starts", file=sys.stderr)
    remove_stale_temps(run_dir)
    remove_stale_temps(run_dir / "logs", recursive=True)
    for name in RESULTS:
        (run_dir / name).unlink(missing_ok=True)
    if eval_out is not None:
        Path(eval_out).unlink(missing_ok=True)
    return run_dir, payload


def train(cfg: Any, plan: ContactPlan | None = None, run: RunConfig | None = None) -> dict[str, Any]:
    """Train ``cfg.algorithm`` and return a summary (run folder, episodes, timings, final evaluation)."""
    run = run if run is not None else check_run(cfg, "train")
    apply_runtime(run)
    name = run.algorithm.name
    run_dir, payload = prepare_run_dir(cfg, run)
    seed = run.root.seed
    torch.manual_seed(seed)
    plan = plan if plan is not None else build_contact_plan(run.plan)
    n_envs = run.train.envs
    env = env_for(run.plan, run.env, plan, run.root.device, seed * TRAIN_SEED_STRIDE, batch_size=n_envs)
    agent = agent_for(run.algorithm, env, seed)
    learner = agent.learner
    identity = run_identity(cfg)
    rounds_total = run.train.rounds

    ckpt_path = run_dir / CHECKPOINT
    rounds_done, updates, history, trained_s, log_rows, imitation = 0, 0, [], 0.0, {}, []
    if payload is not None:
        learner.load_state_dict(payload["model"])
        learner.load_optimizer_state(payload["optimizer"])
        torch.set_rng_state(payload["torch_rng"])
        env.restore_episode_seeds(payload["env_seeds"])
        rounds_done, updates = payload["progress"]["rounds"], payload["progress"]["updates"]
        trained_s = float(payload["progress"].get("train_s", 0.0))  # time of the interrupted session(s)
        history = payload["history"]
        log_rows = payload["progress"]["log_rows"]
        imitation = payload.get(
            "imitation", []
        )  # the expert's episodes (absent before a checkpoint kept them)
    exp_name = f"{name}-{run.plan.scenario.name}-{run.env.mode.name}-s{seed}"
    trim_csv_logs(csv_scalar_dir(run_dir, exp_name), log_rows)
    log = RunLog(make_logger(cfg, run_dir, exp_name=exp_name), log_rows)

    started = time.perf_counter()

    def checkpoint(env_seeds: torch.Tensor) -> None:
        save_checkpoint(
            {
                "meta": {"algorithm": name, "identity": identity, "logger": run.logger.backend},
                "model": learner.state_dict(),
                "optimizer": learner.optimizer_state(),
                "torch_rng": torch.get_rng_state(),
                "env_seeds": env_seeds,
                "progress": {
                    "rounds": rounds_done,
                    "updates": updates,
                    "train_s": trained_s + time.perf_counter() - started,
                    "log_rows": log.flush(),
                },
                "history": history,
                "imitation": imitation,
            },
            ckpt_path,
        )

    if payload is None and run.algorithm.a2c.imitate != "none":  # a resumed run has done it
        imitation = imitate(env, agent.learner, run, log)
        checkpoint(env.next_episode_seeds)  # the A2C collector starts with a fresh reset
    a2c = run.algorithm.a2c
    behaviour = agent.policy
    if a2c.kickstart_coef > 0:  # every transition also carries the expert's choice
        behaviour = TensorDictSequential(agent.policy, ExpertLabels(make_expert(env, a2c.imitate)))
    remaining = rounds_total - rounds_done
    if remaining > 0:
        collector = window_collector(env, behaviour, run, remaining * n_envs)
        bar = _progress(run, rounds_total * n_envs, rounds_done * n_envs)
        for batch in collector:
            kickstart = a2c.kickstart_weight(len(history))
            logs = learner.update(batch, kickstart=kickstart)
            if kickstart > 0:
                logs["train/kickstart_weight"] = kickstart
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
                    log.log(f"train/episode/{key}", history[-1][key], step=episode)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(mcr=f"{history[-1]['mcr']:.3f}")
            for key, value in logs.items():
                log.log(key, value, step=updates)
            if bool(done[:, -1].all()):
                rounds_done += 1
                if rounds_done % run.train.checkpoint_every == 0 or rounds_done == rounds_total:
                    checkpoint(env.episode_seeds)  # the collector has reset the envs for the next round
        collector.shutdown()
        if bar is not None:
            bar.close()
    train_s = trained_s + time.perf_counter() - started  # over all sessions of a resumed run
    result = evaluate(cfg, policy=agent.policy, plan=plan, out=run.eval.out or run_dir / "eval.json", run=run)
    log.log("eval/mcr", result["mean"]["mcr"], step=len(history))
    log.log("eval/completed", result["mean"]["completed"], step=len(history))
    summary = {
        "run_dir": str(run_dir),
        "episodes": len(history),
        "updates": updates,
        "train_s": train_s,
        "history": history,
        "eval": result,
    }
    if run.algorithm.a2c.imitate != "none":
        # the expert's episodes, before the learner's first
        summary["imitation"] = {"expert": run.algorithm.a2c.imitate, "episodes": imitation}
    write_json({k: v for k, v in summary.items() if k != "eval"}, run_dir / "train_summary.json")
    log.finish()
    return summary


def imitate(env, learner, run: RunConfig, log: RunLog) -> list[dict]:
    """Behaviour cloning before A2C (``algorithm.imitate``, beyond the paper): the expert drives the training
    envs for ``algorithm.imitation_episodes`` episodes and the learner takes an imitation step on each window
    they collect. Returns the expert's episodes (their final MCR and completions)."""
    a2c = run.algorithm.a2c
    expert = make_expert(env, a2c.imitate)
    collector = window_collector(env, expert, run, a2c.imitation_episodes)
    episodes: list[dict] = []
    for step, batch in enumerate(collector):
        for key, value in learner.update(batch, imitate=True).items():
            log.log(key, value, step=step)
        done = batch["next", "done"][..., 0]
        for b, t in torch.nonzero(done).tolist():
            final = batch["next", "metrics"][b, t]
            episodes.append({"mcr": float(final["mcr"]), "completed": int(final["completed"])})
            log.log("imitate/episode/mcr", episodes[-1]["mcr"], step=len(episodes) - 1)
    collector.shutdown()
    return episodes


def window_collector(env, policy, run: RunConfig, episodes: int) -> Collector:
    """A collector of ``episodes`` episodes over the ``train.envs`` training envs, one batch per window of
    ``algorithm.minibatch_slots`` slots: each batch is one learner update."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        return Collector(
            env,
            policy,
            frames_per_batch=run.algorithm.a2c.minibatch_slots * run.train.envs,
            total_frames=episodes * env.plan.n_slots,
        )


def _progress(run: RunConfig, total: int, done: int):
    if not run.train.progress:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=done, desc=f"{run.algorithm.name} {run.plan.scenario.name}", unit="ep")


@hydra.main(config_path=str(CONF_DIR), config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    summary = train(cfg)
    ev = summary["eval"]["mean"]
    print(
        f"trained {summary['episodes']} episodes in {summary['train_s']:.0f} s; evaluation: completed "
        f"{ev['completed']:.1f}, MCR {ev['mcr']:.4f}; run folder {summary['run_dir']}"
    )


if __name__ == "__main__":
    run_entry_point(main)
