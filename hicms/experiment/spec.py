"""An experiment's schema (conf/experiment/*.yaml), the metrics it reads, the point a job stands for and the
jobs its sweep launches."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from omegaconf import OmegaConf

from hicms.config import CONF_DIR, build, expand_sweep, hydra_context, integer_key, require, to_container
from hicms.missions import EPISODE_FIELDS

RESULT_FILE = "result.json"
BOUND_FILE = (
    "bound.json"  # a ``python -m hicms.bound`` run's result, read by the report for the bound's share
)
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

    # conf/config.yaml's experiment section says what each key means and holds its values outside a sweep
    name: str | None
    title: str | None
    x: str | None
    x_label: str | None
    metrics: list[str] | None
    panel: str | None
    plots: dict[str, list[str]] | None
    eval_seed_stride: int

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
