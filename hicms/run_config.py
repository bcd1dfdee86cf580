"""The run-level sections of the configuration (seed, device, train, eval, logger, export) typed and checked
together with every other section before an entry point does any work.

``check_run(cfg, entry)`` is the first call of every entry point: it builds each section's dataclass (a key
that no dataclass knows is refused, ``+key`` included), checks the values that span sections (an update never
spans two episodes, the env runs the algorithm's action structure) and that the device exists, and that every
output the entry point will write can be written, so that no training, evaluation or solve runs only to lose
its result.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from hicms.atomic import TEMP_MARK
from hicms.checkpoint import CHANGEABLE_FOR_EVALUATION, require_checkpoint_file
from hicms.config import (
    ConfigError,
    EnvSetup,
    PlanConfig,
    build,
    env_setup,
    plan_config,
    require,
    to_container,
)

# seeds of torch's generators and of the mission draws (training seed s draws from s * 1e6 + episode)
MAX_SEED = 2**32
ENTRY_POINTS = ("train", "evaluate", "diagnose", "export", "bound", "experiment", "run")
LOGGERS = ("csv", "wandb", "tensorboard")
WANDB_MODES = ("offline", "online", "disabled")


@dataclass
class TrainConfig:
    envs: int
    episodes: int | None  # None for a rule-based algorithm: nothing to train
    checkpoint_every: int
    resume: bool
    reuse_from: str | None
    out_dir: str | None
    progress: bool

    def validate(self, path: str) -> None:
        require(self.envs > 0, f"{path}.envs", self.envs, "must be a positive count")
        if self.episodes is not None:
            require(self.episodes >= 0, f"{path}.episodes", self.episodes, "must be a count >= 0")
            require_rounds(self.episodes, f"{path}.episodes", self.envs)
        require(
            self.checkpoint_every > 0,
            f"{path}.checkpoint_every",
            self.checkpoint_every,
            "must be a positive count of rounds",
        )
        if self.reuse_from is not None:
            require(Path(self.reuse_from).is_dir(), f"{path}.reuse_from", self.reuse_from, "no such folder")

    @property
    def rounds(self) -> int:
        return self.episodes // self.envs


@dataclass
class EvalConfig:
    episodes: int
    seed: int
    deterministic: bool
    out: str | None
    # sections in which a checkpoint's training may differ from this evaluation (cross-evaluation)
    allow_changed: list[str]

    def validate(self, path: str) -> None:
        require(self.episodes > 0, f"{path}.episodes", self.episodes, "must be a positive count")
        if self.out is not None:
            require(
                self.out.endswith(".json"),
                f"{path}.out",
                self.out,
                "a JSON file: its name ends in .json (no checkpoint or other file is overwritten)",
            )
        require(0 <= self.seed < MAX_SEED, f"{path}.seed", self.seed, "must lie in [0, 2**32)")
        for key in self.allow_changed:
            require(
                key in CHANGEABLE_FOR_EVALUATION,
                f"{path}.allow_changed",
                key,
                f"one of {CHANGEABLE_FOR_EVALUATION} (what defines the policy's agents, observations and "
                "actions must match its checkpoint)",
            )


@dataclass
class LoggerConfig:
    """The ``logger`` group's file (conf/logger/, which holds the values); project, group, tags and mode
    are wandb's."""

    backend: str
    project: str | None
    group: str | None
    tags: list[str]
    mode: str

    def validate(self, path: str) -> None:
        require(self.backend in LOGGERS, f"{path}.backend", self.backend, f"must be one of {LOGGERS}")
        require(self.mode in WANDB_MODES, f"{path}.mode", self.mode, f"must be one of {WANDB_MODES}")


@dataclass
class ExportConfig:
    dir: str


@dataclass
class RootConfig:
    """The top-level scalars: seed, device, threads and the checkpoint to evaluate."""

    seed: int
    device: str
    torch_threads: int | None
    checkpoint: str | None

    def validate(self, path: str) -> None:
        require(0 <= self.seed < MAX_SEED, "seed", self.seed, "must lie in [0, 2**32)")
        if self.torch_threads is not None:
            require(
                self.torch_threads > 0,
                "torch_threads",
                self.torch_threads,
                "must be a positive count or null",
            )
        check_device(self.device)


@dataclass
class RunConfig:
    """Every section of a composed configuration, validated."""

    root: RootConfig
    plan: PlanConfig
    env: EnvSetup
    train: TrainConfig
    eval: EvalConfig
    logger: LoggerConfig
    export: ExportConfig
    algorithm: Any  # hicms.algorithms.AlgorithmSpec
    bound: Any  # hicms.bound.BoundConfig
    experiment: Any  # hicms.experiment.ExperimentConfig, or None outside a sweep


# every top-level key of conf/config.yaml and its groups; hydra's own section is not part of a task's config
ROOT_KEYS = (
    "seed",
    "device",
    "torch_threads",
    "checkpoint",
    *("scenario", "ground", "time", "geometry", "links", "sgl"),
    *("missions", "mode", "resources", "env", "faults"),
    *("algorithm", "train", "eval", "logger", "export", "bound", "experiment"),
)


def require_rounds(episodes: int, key: str, envs: int) -> None:
    """Episodes run in rounds of ``train.envs`` scenarios at once: a count that is not a multiple is refused."""
    require(
        episodes % envs == 0,
        key,
        episodes,
        f"episodes run in rounds of train.envs={envs}: give a multiple of {envs} "
        f"(e.g. {envs * max(1, round(episodes / envs))})",
    )


def section(cfg: Any, key: str) -> Any:
    """A section's plain value (interpolations resolved), with a named error where one cannot resolve."""
    try:
        return to_container(OmegaConf.select(cfg, key, default=None, throw_on_resolution_failure=True))
    except Exception as err:  # OmegaConf raises several types for a broken interpolation
        raise ConfigError(f"{key}: cannot be resolved ({err})") from err


def train_section(cfg: Any, learned: bool) -> dict[str, Any]:
    """The train section; a rule-based algorithm has no ``algorithm.episodes``, so ``train.episodes`` (its
    interpolation) is None for it instead of failing to resolve."""
    data = {}
    for key in cfg.get("train") or {}:
        try:
            data[key] = section(cfg, f"train.{key}")
        except ConfigError:
            if learned or key != "episodes":
                raise
            data[key] = None
    return data


def check_run(cfg: Any, entry: str) -> RunConfig:
    """Validate the whole configuration for ``entry`` (one of ``ENTRY_POINTS``) before any work."""
    from hicms.algorithms import algorithm_spec

    unknown = sorted(set(cfg.keys()) - set(ROOT_KEYS))
    if unknown:
        raise ConfigError(f"{unknown[0]}: unknown key (known: {', '.join(ROOT_KEYS)})")
    spec = algorithm_spec(cfg)
    run = RunConfig(
        root=build(RootConfig, {k: section(cfg, k) for k in RootConfig.__dataclass_fields__ if k in cfg}, ""),
        plan=plan_config(cfg),
        env=env_setup(cfg),
        train=build(TrainConfig, train_section(cfg, spec.learned), "train"),
        eval=build(EvalConfig, section(cfg, "eval"), "eval"),
        logger=build(LoggerConfig, section(cfg, "logger"), "logger"),
        export=build(ExportConfig, section(cfg, "export"), "export"),
        algorithm=spec,
        bound=None,
        experiment=None,
    )
    if spec.learned:
        require_rounds(spec.a2c.imitation_episodes, "algorithm.imitation_episodes", run.train.envs)
        require(
            run.train.episodes > 0 or spec.a2c.imitation_episodes > 0,
            "train.episodes",
            run.train.episodes,
            "must be > 0 (0, behaviour cloning alone, only with algorithm.imitation_episodes > 0)",
        )
    run.env.faults.check_slot_length(run.plan.time.slot_s)
    from hicms.bound import BoundConfig
    from hicms.experiment import ExperimentConfig, experiment_config

    run.bound = build(BoundConfig, section(cfg, "bound"), "bound")
    if entry == "experiment" or OmegaConf.select(cfg, "experiment.name", default=None) is not None:
        run.experiment = experiment_config(cfg)
    else:
        known = set(ExperimentConfig.__dataclass_fields__)
        extra = sorted(set(section(cfg, "experiment") or {}) - known)
        if extra:
            raise ConfigError(f"experiment.{extra[0]}: unknown key (known: {', '.join(sorted(known))})")
    require(
        run.env.env.action_structure == spec.action_structure,
        "env.action_structure",
        run.env.env.action_structure,
        f"algorithm={spec.name} runs the {spec.action_structure!r} structure (the env runs the algorithm's "
        "own action sets, so a result is never labelled with another algorithm)",
    )
    n_slots = run.plan.time.n_slots
    if spec.learned and entry in ("train", "experiment", "run"):
        require(
            n_slots % spec.a2c.minibatch_slots == 0,
            "algorithm.minibatch_slots",
            spec.a2c.minibatch_slots,
            f"must divide time.n_slots={n_slots}, so that an update never spans two episodes "
            "and every round ends on a checkpoint boundary",
        )
    if entry in ("evaluate", "diagnose") and spec.learned:
        require(
            run.root.checkpoint is not None,
            "checkpoint",
            run.root.checkpoint,
            f"algorithm={spec.name} is learned: give checkpoint=PATH (a checkpoint.pt written by hicms.train)",
        )
        require_checkpoint_file(run.root.checkpoint)
    if run.root.checkpoint is not None and not spec.learned:
        raise ConfigError(
            f"checkpoint={run.root.checkpoint!r}: algorithm={spec.name} is rule-based and uses no checkpoint"
        )
    if entry == "train":
        require(
            spec.learned,
            "algorithm",
            spec.name,
            f"is rule-based: there is nothing to train; evaluate it with python -m hicms.evaluate "
            f"algorithm={spec.name}",
        )
    return run


def apply_runtime(run: RunConfig) -> None:
    """Process-wide settings of a run: torch's intra-op thread count (null keeps torch's)."""
    if run.root.torch_threads is not None:
        import torch

        torch.set_num_threads(run.root.torch_threads)


def check_device(device: str) -> None:
    """A device that exists on this machine: cpu, or cuda[:N] where CUDA sees N."""
    import torch

    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError) as err:
        raise ConfigError(f"device={device!r}: not a device name (cpu, cuda or cuda:N)") from err
    require(dev.type in ("cpu", "cuda"), "device", device, "must be cpu, cuda or cuda:N")
    require(dev.type != "cpu" or dev.index in (None, 0), "device", device, "the CPU is cpu (or cpu:0)")
    if dev.type == "cuda":
        require(torch.cuda.is_available(), "device", device, "no CUDA device is visible on this machine")
        count = torch.cuda.device_count()
        require(
            dev.index is None or dev.index < count,
            "device",
            device,
            f"this machine has {count} CUDA device(s): cuda:0..cuda:{count - 1}",
        )


def writable_folder(key: str, value: str | Path) -> Path:
    """``value`` as a folder that exists or can be made, and can be written (probed, not assumed)."""
    path = Path(value)
    require(not (path.exists() and not path.is_dir()), key, str(value), "is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".write-probe{TEMP_MARK}{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as err:
        raise ConfigError(f"{key}={str(value)!r}: cannot write there ({err.strerror or err})") from err
    return path


def writable_file(key: str, value: str | Path) -> Path:
    """``value`` as a file path whose folder can be written and that is not itself a folder."""
    path = Path(value)
    require(not path.is_dir(), key, str(value), "is a folder: give a file path")
    writable_folder(key, path.parent if str(path.parent) else Path("."))
    return path
