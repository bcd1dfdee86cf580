"""The Hydra configuration composed outside a Hydra app (tests, notebooks, sweeps and their reports)."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

from omegaconf import DictConfig

from hicms.config.base import CONF_DIR, ConfigError


@contextmanager
def hydra_context():
    """Hydra initialised on the project's ``conf/`` outside a Hydra app, for ``hydra.compose``; yields its
    config loader. Hydra's global state is cleared before and after, so a process may enter it again (tests,
    a sweep's report, a notebook)."""
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            yield GlobalHydra.instance().config_loader()
    finally:
        GlobalHydra.instance().clear()


def require_scenario_name(overrides: list[str]) -> None:
    """A command line that swaps a domain (``domain@scenario.domains.D1=...``) or the file or source a domain
    flies must also set ``scenario.name``: the stock name would label outputs as the stock scenario."""
    keys = [o.lstrip("+~").split("=", 1)[0] for o in overrides]
    changed = [
        k
        for k in keys
        if k.startswith("domain@scenario.domains.")
        or (
            k.startswith("scenario.domains.")
            and k.endswith((".constellation", ".constellation.tle_file", ".constellation.source"))
        )
    ]
    if changed and "scenario.name" not in keys:
        raise ConfigError(
            f"{changed[0]}: changes the scenario's satellites, so outputs would carry the stock scenario's name; "
            "name the scenario too (scenario.name=...)"
        )


def compose(
    overrides: list[str] | None = None, config_name: str = "config", config_dir: str | Path | None = None
) -> DictConfig:
    """Compose the project configuration outside a Hydra app (tests, notebooks); ``config_dir`` is a folder of
    the user's own config groups (``domain/``, ``scenario/`` ...) added to the search path as ``--config-dir``
    is on a command line: after the project's, so its files need names of their own."""
    from hydra import compose as hydra_compose

    overrides = list(overrides or [])
    require_scenario_name(overrides)
    if config_dir is not None:
        folder = Path(config_dir).expanduser().resolve()
        if not folder.is_dir():
            raise ConfigError(f"config_dir={str(config_dir)!r}: not a folder")
        overrides.insert(0, f"hydra.searchpath=['file://{folder}']")
    with hydra_context():
        return hydra_compose(config_name=config_name, overrides=overrides)


def expand_sweep(arguments: list[str]) -> list[list[str]]:
    """The jobs, each as its overrides in launch order, that Hydra's basic sweeper makes of ``arguments``
    (sweep params followed by the command line; a glob() over a config group lists the group's options)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    with hydra_context() as loader:
        parsed = OverridesParser.create(config_loader=loader).parse_overrides(list(arguments))
    return BasicSweeper.split_arguments(parsed, None)[0]
