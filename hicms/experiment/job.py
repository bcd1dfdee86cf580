"""One sweep point run: train and/or evaluate into the job's folder and leave ``result.json``, or take a
finished result of the same identity (its own, or an archive's)."""

from __future__ import annotations

import time
import traceback
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from hicms.atomic import write_json
from hicms.experiment.evaluate import evaluate
from hicms.experiment.identity import effective_eval_seed, job_identity
from hicms.experiment.reuse import finished_result, reusable_result
from hicms.experiment.spec import RESULT_FILE, point_of
from hicms.experiment.train import train
from hicms.run_config import check_run
from hicms.version import RESULTS_VERSION, running_code


def run_point(cfg: DictConfig, job_dir: str | Path, overrides: list[str]) -> dict[str, Any]:
    """Train and/or evaluate one sweep point into ``job_dir``; returns (and writes) its result.json.

    A job is not run again when its result exists: with ``train.resume=true``, the job folder's own finished
    result of the same identity stands; with ``train.reuse_from=FOLDER``, a finished result of the same
    identity under FOLDER (an archive, ``python -m hicms.report --archive``) is copied in, relabelled with
    this job's experiment and overrides and marked ``reused_from``."""
    job_dir = Path(job_dir)
    out = job_dir / RESULT_FILE
    try:
        identity = job_identity(cfg)
    except Exception:
        # a configuration that cannot be identified runs, and fails there with its error recorded
        identity = None
    resume = OmegaConf.select(cfg, "train.resume", default=False)
    if identity is not None and resume and (done := finished_result(out, identity)):
        return done
    source = OmegaConf.select(cfg, "train.reuse_from", default=None)
    if (
        identity is not None
        and source is not None
        and (found := reusable_result(source, identity)) is not None
    ):
        record, path = found
        record = {
            **record,
            **point_of(cfg),
            "overrides": list(overrides),
            "identity": identity,
            "results_version": RESULTS_VERSION,
            "reused_from": str(path),
        }
        write_json(record, out)
        return record
    out.unlink(missing_ok=True)  # a stale result must not outlive a rerun that dies without writing one
    started = time.perf_counter()
    record: dict[str, Any] = {
        "experiment": None,
        "overrides": list(overrides),
        "identity": identity,
        "results_version": RESULTS_VERSION,
        "code": running_code(),
    }
    try:
        record.update(point_of(cfg))
        cfg = OmegaConf.merge(
            cfg, {"eval": {"seed": effective_eval_seed(cfg)}, "train": {"out_dir": str(job_dir)}}
        )
        run = check_run(cfg, "experiment")  # every section, once, before any work
        if run.algorithm.learned:
            summary = train(cfg, run=run)
            evaluation, history, train_s = summary["eval"], summary["history"], summary["train_s"]
        else:
            evaluation, history, train_s = evaluate(cfg, run=run), None, 0.0
    except BaseException as err:
        record.update(
            status="failed",
            error=f"{type(err).__name__}: {err}",
            traceback=traceback.format_exc(),
            wall_s=time.perf_counter() - started,
        )
        write_json(record, out)
        raise
    record.update(evaluation)
    record.update(status="ok", history=history, train_s=train_s, wall_s=time.perf_counter() - started)
    write_json(record, out)
    return record
