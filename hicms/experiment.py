"""One point of a paper experiment: the job that Hydra multirun sweeps (conf/experiment/*.yaml).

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

import hashlib
import json
import subprocess
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf

from hicms.algorithms import LEARNED
from hicms.atomic import write_json
from hicms.cli import hydra_task, run_entry_point
from hicms.config import (
    CONF_DIR,
    build,
    expand_sweep,
    hydra_context,
    integer_key,
    require,
    resolve_data_path,
    to_container,
)
from hicms.evaluate import EPISODE_FIELDS, evaluate
from hicms.run_config import check_run
from hicms.train import train
from hicms.version import RESULTS_VERSION

RESULT_FILE = "result.json"
# x of a training curve: the training episode, read from the history instead of the configuration
EPISODE_X = "episode"
EPISODE_METRICS = (*EPISODE_FIELDS, "stored_end", "mcr")
DOMAIN_METRICS = ("generated", "completed", "delivered", "cm_share_of_delivered")
_ABSENT = object()


def experiment_names() -> list[str]:
    """The experiments shipped in conf/experiment."""
    return sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))


@dataclass
class ExperimentConfig:
    """The ``experiment:`` section of conf/config.yaml, set by a conf/experiment file."""

    name: str | None = None
    title: str | None = None
    x: str | None = None
    x_label: str | None = None
    metrics: list[str] | None = None
    panel: str | None = None
    plots: dict[str, list[str]] | None = None
    eval_seed_stride: int = 100

    def validate(self, path: str) -> None:
        require(
            self.name is not None,
            f"{path}.name",
            self.name,
            "not a sweep: choose an experiment with "
            f"+experiment=NAME (one of {', '.join(experiment_names())})",
        )
        require(self.x is not None, f"{path}.x", self.x, "give the config key on the x axis (or 'episode')")
        require(bool(self.metrics), f"{path}.metrics", self.metrics, "give at least one metric")
        for metric in self.metrics:
            check_metric(metric, f"{path}.metrics")
        require(self.eval_seed_stride >= 0, f"{path}.eval_seed_stride", self.eval_seed_stride, "must be >= 0")


def check_metric(metric: str, path: str) -> None:
    """A metric is a field of an evaluation episode or ``per_domain.<domain>.<field>``."""
    parts = metric.split(".")
    ok = metric in EPISODE_METRICS or (
        len(parts) == 3 and parts[0] == "per_domain" and parts[2] in DOMAIN_METRICS
    )
    require(
        ok,
        path,
        metric,
        f"unknown metric (an episode field {EPISODE_METRICS} or "
        f"per_domain.<domain>.<one of {DOMAIN_METRICS}>)",
    )


def metric_value(episode: dict[str, Any], metric: str) -> float:
    """An evaluation episode's value of ``metric`` (a field, or a path such as per_domain.D2.delivered)."""
    value: Any = episode
    for part in metric.split("."):
        value = value[part]
    return float(value)


def experiment_config(cfg: Any) -> ExperimentConfig:
    """The validated ``experiment`` section; its x and panel keys and domain metrics must exist in ``cfg``."""
    exp = build(ExperimentConfig, to_container(cfg.get("experiment")), "experiment")
    for key, label in ((exp.x, "experiment.x"), (exp.panel, "experiment.panel")):
        if key is not None and key != EPISODE_X:
            require(
                OmegaConf.select(cfg, key, default=_ABSENT) is not _ABSENT, label, key, "no such config key"
            )
    episodes = integer_key(cfg, "eval.episodes", minimum=1)
    require(
        exp.eval_seed_stride == 0 or exp.eval_seed_stride >= episodes,
        "experiment.eval_seed_stride",
        exp.eval_seed_stride,
        f"seeds would share mission draws: use 0 or at least eval.episodes={episodes}",
    )
    domains = [str(d.name) for d in cfg.scenario.domains.values()]
    for metric in exp.metrics:
        if metric.startswith("per_domain."):
            require(
                metric.split(".")[1] in domains,
                "experiment.metrics",
                metric,
                f"scenario {cfg.scenario.name} has domains {domains}",
            )
    return exp


def point_of(cfg: Any) -> dict[str, Any]:
    """What the report groups a job by: its experiment, algorithm, seed, x and panel values."""
    exp = cfg.get("experiment") or {}

    def value(key: str | None) -> Any:
        if key is None or key == EPISODE_X:
            return None
        return to_container(OmegaConf.select(cfg, key, default=None))

    return {
        "experiment": exp.get("name"),
        "algorithm": cfg.algorithm.name,
        "scenario": cfg.scenario.name,
        "mode": cfg.mode.name,
        "n_domains": len(cfg.scenario.domains),
        "seed": integer_key(cfg, "seed", minimum=0),
        "x_key": exp.get("x"),
        "x": value(exp.get("x")),
        "panel_key": exp.get("panel"),
        "panel": value(exp.get("panel")),
        "spec": to_container(exp),
    }


# configuration keys that cannot change a job's result: where it runs and logs, whether it resumes, and
# the experiment's own labels (its evaluation seed stride enters through the effective evaluation seed)
NOT_IDENTITY = ("train.resume", "train.reuse_from", "train.out_dir", "train.progress", "logger", "experiment")
# keys added after results were archived, with the value that reproduces the earlier behaviour: at that value
# a key is left out of the identity, so archived jobs keep theirs (and are reused) and a job that sets it
# otherwise is a new job
IDENTITY_DEFAULTS = {
    "mode.burst.rate_on_top": False,
    "eval.allow_changed": [],
    "env.relay_credit": "unconditional",
    "env.tms_aux_when": "always",
    "algorithm.advantage": "td0",
    "algorithm.gae_lambda": 0.95,
    "algorithm.normalize_advantage": False,
}


def job_identity(cfg: Any) -> str:
    """A digest of everything that decides a job's result: the configuration without ``NOT_IDENTITY`` (and
    without ``IDENTITY_DEFAULTS`` keys at their default), the effective evaluation seed and
    ``RESULTS_VERSION``. Two jobs of different sweeps or experiments with the same identity have the same
    result (training and evaluation are deterministic), so one can stand for the other. Interpolations are
    kept as written (their values follow from the rest, and some cannot resolve: a rule-based algorithm has
    no ``algorithm.episodes``), as in a job's saved .hydra/config.yaml."""
    container = OmegaConf.to_container(cfg, resolve=False)
    for key in (*NOT_IDENTITY, *IDENTITY_DEFAULTS):
        *parents, last = key.split(".")
        node = container
        for part in parents:
            node = node.get(part, {}) if isinstance(node, dict) else {}
        if isinstance(node, dict) and last in node:
            if key not in IDENTITY_DEFAULTS or node[last] == IDENTITY_DEFAULTS[key]:
                node.pop(last)
    digests = tle_digests(cfg)
    for key in digests:  # a TLE file is its contents, wherever it lies (Walker identities are unchanged)
        container["scenario"]["domains"][key]["constellation"].pop("tle_file")
    container = _canonical(container)
    container["effective_eval_seed"] = effective_eval_seed(cfg)
    if digests:
        container["tle_sha256"] = digests
    container["results_version"] = RESULTS_VERSION
    text = json.dumps(container, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def tle_digests(cfg: Any) -> dict[str, str | None]:
    """Each TLE domain's file by the SHA-256 of its contents (None for a missing file, which the plan names)."""
    out = {}
    for key, domain in (OmegaConf.select(cfg, "scenario.domains", default=None) or {}).items():
        con = domain.get("constellation") or {}
        if con.get("source") == "tle" and con.get("tle_file"):
            path = resolve_data_path(str(con.tle_file))
            out[key] = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None
    return out


def effective_eval_seed(cfg: Any) -> int:
    """The first evaluation draw of a job: ``eval.seed + seed * experiment.eval_seed_stride``, so that each
    training seed is evaluated on its own draws and the algorithms of one seed share them."""
    stride = ExperimentConfig.eval_seed_stride
    if OmegaConf.select(cfg, "experiment.eval_seed_stride", default=None) is not None:
        stride = integer_key(cfg, "experiment.eval_seed_stride", minimum=0)
    return integer_key(cfg, "eval.seed", minimum=0) + integer_key(cfg, "seed", minimum=0) * stride


def _canonical(node: Any) -> Any:
    """A whole float as its integer: ``sgl.fixed_rate_mbps=60`` on a command line and the default ``60.0``
    are one value to the typed configuration (a float key reads both alike), so a sweep point equal to the
    default (the SGL-rate sweep's 60 Mbps, the E_max sweep's 100 kJ, the K = 3 scalability point) is one job.
    Integer keys read a whole float as its integer too (``hicms.config.integer_key`` and the typed sections),
    so ``survival_slots=3.0`` is the job ``3`` in every respect."""
    if isinstance(node, dict):
        return {key: _canonical(value) for key, value in node.items()}
    if isinstance(node, list):
        return [_canonical(value) for value in node]
    if isinstance(node, float) and node.is_integer():
        return int(node)
    return node


def _identity_of(result_path: Path, record: dict[str, Any]) -> str | None:
    """A result's job identity: recorded, or from the job's saved .hydra/config.yaml (older results)."""
    if record.get("identity"):
        return str(record["identity"])
    config = result_path.parent / ".hydra" / "config.yaml"
    try:
        return job_identity(OmegaConf.load(config)) if config.is_file() else None
    except Exception:  # an unreadable config identifies nothing
        return None


def finished_result(result_path: Path, identity: str) -> dict[str, Any] | None:
    """The result at ``result_path`` when it finished (status ok) as a job of ``identity``, else None."""
    try:
        record = json.loads(result_path.read_text())
    except (OSError, ValueError):  # missing, unreadable, not text or not JSON: no finished result
        return None
    if not isinstance(record, dict) or record.get("status") != "ok":
        return None
    return record if _identity_of(result_path, record) == identity else None


# a plain dict, not functools.lru_cache: the joblib launcher pickles the task of ``python -m hicms.experiment``
# by value, and a cache wrapper would be pickled by reference to ``__main__``, which its workers cannot resolve
_ARCHIVE_INDEXES: dict[Path, dict[str, Path]] = {}


def _archive_index(folder: Path) -> dict[str, Path]:
    """Identity -> path of every finished result under ``folder`` (the first in path order), read once per
    process: a sweep's jobs all look up the same archive, and identifying a result without a recorded
    identity means hashing its saved config (about 1.4 s for the ~100 results of docs/runs)."""
    if folder in _ARCHIVE_INDEXES:
        return _ARCHIVE_INDEXES[folder]
    index: dict[str, Path] = {}
    for path in sorted(folder.rglob(RESULT_FILE)):
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(record, dict) and record.get("status") == "ok":
            identity = _identity_of(path, record)
            if identity is not None:
                index.setdefault(identity, path)
    _ARCHIVE_INDEXES[folder] = index
    return index


def reusable_result(folder: str | Path, identity: str) -> tuple[dict[str, Any], Path] | None:
    """A finished result of ``identity`` anywhere under ``folder`` (the first in path order), and its path;
    the folder is indexed once per process (an archive does not change during a sweep), and a hit is read
    and checked again."""
    path = _archive_index(Path(folder).resolve()).get(identity)
    record = None if path is None else finished_result(path, identity)
    return None if record is None else (record, path)


def sweep_jobs(name: str, overrides: list[str] | tuple[str, ...] = ()) -> list[list[str]]:
    """The jobs that ``python -m hicms.experiment +experiment=NAME OVERRIDES`` launches, each as its overrides,
    in launch order: Hydra's basic sweeper expands the experiment's ``hydra.sweeper.params`` followed by the
    command line, whose value for a swept key replaces the experiment's."""
    from hydra import compose as hydra_compose

    require(name in experiment_names(), "experiment", name, f"known: {', '.join(experiment_names())}")
    with hydra_context():
        hydra_cfg = hydra_compose(
            config_name="config", overrides=[f"+experiment={name}"], return_hydra_config=True
        ).hydra
        params = [f"{key}={value}" for key, value in hydra_cfg.sweeper.params.items()]
    return expand_sweep([*params, f"+experiment={name}", *overrides])


def pending_jobs(
    archive: str | Path, names: list[str], overrides: list[str] | tuple[str, ...] = ()
) -> dict[str, tuple[int, list[list[str]]]]:
    """For each experiment, its number of jobs and those of them without a finished result of their identity
    under ``archive``: what a sweep with ``train.reuse_from=ARCHIVE`` would still run."""
    from hydra import compose as hydra_compose

    index = _archive_index(Path(archive).resolve())
    plans = {name: sweep_jobs(name, overrides) for name in names}
    out = {}
    with hydra_context():
        for name, jobs in plans.items():
            missing = [
                job
                for job in jobs
                if job_identity(hydra_compose(config_name="config", overrides=job)) not in index
            ]
            out[name] = (len(jobs), missing)
    return out


def code_commit() -> str | None:
    """The git commit of the code that runs, marked when its working tree has changes; None outside a git
    checkout. Recorded in every result, so a report of archived runs can name the code that made them."""
    repo = CONF_DIR.parent
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=repo,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return f"{head} (with uncommitted changes)" if dirty else head


_RUNNING_CODE: list[str | None] = []


def running_code() -> str | None:
    """The commit of the code this process runs: ``code_commit()`` when it first asks, not at each job (a
    sweep's process keeps the modules it imported while the checkout moves on)."""
    if not _RUNNING_CODE:
        _RUNNING_CODE.append(code_commit())
    return _RUNNING_CODE[0]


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
        "code": running_code(),
    }
    try:
        record.update(point_of(cfg))
        name = check_run(cfg, "experiment").algorithm.name  # every section is checked before any work
        cfg = OmegaConf.merge(
            cfg, {"eval": {"seed": effective_eval_seed(cfg)}, "train": {"out_dir": str(job_dir)}}
        )
        if name in LEARNED:
            summary = train(cfg)
            evaluation, history, train_s = summary["eval"], summary["history"], summary["train_s"]
        else:
            evaluation, history, train_s = evaluate(cfg), None, 0.0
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


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    record = run_point(cfg, hc.runtime.output_dir, list(hc.overrides.task))
    mean = record["mean"]
    print(
        f"{record['experiment']} {' '.join(record['overrides'])}: completed {mean['completed']:.1f}, "
        f"MCR {mean['mcr']:.4f} ({record['wall_s']:.0f} s)"
    )


if __name__ == "__main__":
    run_entry_point(main)
