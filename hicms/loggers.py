"""Metric loggers: TorchRL's CSV (default), wandb (offline unless asked) and TensorBoard loggers, behind a run
log that writes each step exactly once across resumes."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from omegaconf import OmegaConf

from hicms.atomic import write_text


def make_logger(cfg: Any, run_dir: Path, exp_name: str):
    """The TorchRL logger of ``cfg.logger`` (checked by ``hicms.run_config.LoggerConfig``)."""
    backend = cfg.logger.backend
    if backend == "csv":
        from torchrl.record.loggers import CSVLogger

        return CSVLogger(exp_name=exp_name, log_dir=str(run_dir / "logs"))
    if backend == "tensorboard":
        from torchrl.record.loggers import TensorboardLogger

        return TensorboardLogger(exp_name=exp_name, log_dir=str(run_dir / "logs"))
    from torchrl.record.loggers import WandbLogger

    mode = cfg.logger.mode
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


def csv_scalar_dir(run_dir: Path, exp_name: str) -> Path:
    """Where TorchRL's CSVLogger writes one ``<key>.csv`` per scalar (``step,value`` rows)."""
    return run_dir / "logs" / exp_name / "scalars"


def trim_csv_logs(folder: Path, rows: dict[str, int]) -> None:
    """Cut every scalar CSV under ``folder`` back to the rows that a checkpoint recorded (``rows``: key ->
    count; a key it does not name loses all its rows): what an interrupted run logged after its last
    checkpoint is logged again when it resumes, and must not stand twice."""
    if not folder.is_dir():
        return
    for path in folder.rglob("*.csv"):
        key = path.relative_to(folder).with_suffix("").as_posix()
        keep = rows.get(key, 0)
        lines = path.read_text().splitlines(keepends=True)
        if len(lines) > keep:
            write_text(path, "".join(lines[:keep]))


class RunLog:
    """A training's scalars, held until the next checkpoint and written just before it; the checkpoint keeps
    ``rows`` (how many of each key were written), so that a resumed run's CSV logs hold each step once.
    TensorBoard and wandb cannot be cut back: a run killed between writing its logs and its checkpoint
    repeats one checkpoint interval there."""

    def __init__(self, logger: Any, rows: dict[str, int] | None = None):
        self.logger = logger
        self.rows: dict[str, int] = dict(rows or {})
        self._pending: list[tuple[str, float, int]] = []

    def log(self, key: str, value: float, step: int) -> None:
        self._pending.append((key, float(value), int(step)))

    def flush(self) -> dict[str, int]:
        for key, value, step in self._pending:
            self.logger.log_scalar(key, value, step=step)
            self.rows[key] = self.rows.get(key, 0) + 1
        self._pending.clear()
        return dict(self.rows)

    def finish(self) -> None:
        self.flush()
        experiment = getattr(self.logger, "experiment", None)
        if experiment is not None and hasattr(experiment, "finish"):
            experiment.finish()
