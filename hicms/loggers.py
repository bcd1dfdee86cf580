"""Metric loggers: TorchRL's CSV (default), wandb (offline unless asked) and TensorBoard loggers."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from hicms.config import ConfigError

LOGGERS = ("csv", "wandb", "tensorboard")


def make_logger(cfg: Any, run_dir: Path, exp_name: str):
    backend = cfg.logger.backend
    if backend not in LOGGERS:
        raise ConfigError(f"logger.backend={backend!r}: must be one of {LOGGERS}")
    if backend == "csv":
        from torchrl.record.loggers import CSVLogger

        return CSVLogger(exp_name=exp_name, log_dir=str(run_dir / "logs"))
    if backend == "tensorboard":
        from torchrl.record.loggers import TensorboardLogger

        return TensorboardLogger(exp_name=exp_name, log_dir=str(run_dir / "logs"))
    from torchrl.record.loggers import WandbLogger

    mode = cfg.logger.mode
    if mode not in ("offline", "online", "disabled"):
        raise ConfigError(f"logger.mode={mode!r}: must be offline, online or disabled")
    return WandbLogger(
        exp_name=exp_name,
        offline=mode == "offline",
        save_dir=str(run_dir),
        project=cfg.logger.project,
        group=cfg.logger.group,
        tags=list(cfg.logger.tags),
        mode=mode,
        config=OmegaConf.to_container(cfg, resolve=True),
        log_env_packages=False,
    )
