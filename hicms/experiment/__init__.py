"""Experiments and their apps: the training (``train``), the evaluation (``evaluate``), the action-share
diagnosis (``diagnose``), ``make run``'s main job (``run``), and one point of a paper experiment, the job that
Hydra multirun sweeps (conf/experiment/*.yaml).

Learned algorithms train (the job's folder is the run folder) and are evaluated; rule-based ones are
evaluated. Either way the job leaves ``result.json`` in its folder: the evaluation, the training history (MCR
per episode) for learned algorithms, the job's overrides, the experiment and ``status: ok``; a job that fails
leaves ``status: failed`` with the error, then re-raises so that Hydra reports it too. ``python -m
hicms.report`` reads these files.

    python -m hicms.experiment +experiment=sgl_rate                      # the whole sweep, basic launcher
    python -m hicms.experiment +experiment=sgl_rate hydra/launcher=joblib hydra.launcher.n_jobs=2
    python -m hicms.experiment +experiment=sgl_rate train.episodes=8 sgl.fixed_rate_mbps=20,60,120 seed=0,1
"""

from __future__ import annotations

from hicms.experiment.identity import (
    NOT_IDENTITY,
    effective_eval_seed,
    job_identity,
    tle_digests,
)
from hicms.experiment.reuse import finished_result, pending_jobs, reusable_result
from hicms.experiment.spec import (
    BOUND_FILE,
    DOMAIN_METRICS,
    EPISODE_METRICS,
    EPISODE_X,
    RESULT_FILE,
    ExperimentConfig,
    check_metric,
    experiment_config,
    experiment_names,
    metric_value,
    point_of,
    sweep_jobs,
)
from hicms.version import code_commit, running_code

# the job runs trainings: importing it loads the learners, torchrl and the env, which the archive, the
# identity and the report do not need, so it is imported when first asked for
_FROM_JOB = ("run_point",)


def __getattr__(name: str):
    if name in _FROM_JOB:
        from hicms.experiment import job

        return getattr(job, name)
    raise AttributeError(f"module 'hicms.experiment' has no attribute {name!r}")


__all__ = [
    "DOMAIN_METRICS",
    "EPISODE_METRICS",
    "EPISODE_X",
    "NOT_IDENTITY",
    "BOUND_FILE",
    "RESULT_FILE",
    "ExperimentConfig",
    "check_metric",
    "code_commit",
    "effective_eval_seed",
    "experiment_config",
    "experiment_names",
    "finished_result",
    "job_identity",
    "metric_value",
    "pending_jobs",
    "point_of",
    "reusable_result",
    "run_point",
    "running_code",
    "sweep_jobs",
    "tle_digests",
]
