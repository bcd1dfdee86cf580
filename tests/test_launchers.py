"""The launchers of docs/experiments.md ("Launchers"): every command there composes, the Ray cluster one
without the object-store size that Ray refuses when it joins a running cluster; a tiny sweep runs with the
launcher overrides of the documented Ray (local instance) and submitit_local commands, every job's result is
ok and the report lists the jobs. A launcher's tests are skipped where its extra (``pip install -e
".[ray]"``, ``".[slurm]"``) is not installed."""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
import shutil
import tempfile

import pytest
from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf
from test_experiments import REPO, SGL_SWEEP, run_sweep

from hicms.config import CONF_DIR
from hicms.report import make_report

# each launcher's class, and the plugin and extra of those that an extra installs
LAUNCHERS = {
    "joblib": "JoblibLauncher",
    "ray": "RayLauncher",
    "submitit_local": "LocalLauncher",
    "submitit_slurm": "SlurmLauncher",
}
EXTRAS = {
    "ray": ("hydra_plugins.hydra_ray_launcher", "ray"),
    "submitit": ("hydra_plugins.hydra_submitit_launcher", "slurm"),
}
# Ray reports nothing, and a local instance listens on 127.0.0.1 (Ray on Linux takes the address of the
# machine's network interface otherwise)
RAY_ENV = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}


def documented_commands() -> list[list[str]]:
    """The arguments of every ``python -m hicms.experiment`` command in the Launchers section."""
    text = (REPO / "docs" / "experiments.md").read_text()
    section = text.split("\n## Launchers\n", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"python -m hicms\.experiment ((?:[^\n]*\\\n)*[^\n]*)", section)
    return [shlex.split(command.replace("\\\n", " ")) for command in commands]


COMMANDS = documented_commands()


def launcher_of(command: list[str]) -> str:
    return next(o.split("=", 1)[1] for o in command if o.startswith("hydra/launcher="))


def skip_unless_installed(launcher: str) -> None:
    for family, (plugin, extra) in EXTRAS.items():
        if launcher.startswith(family) and importlib.util.find_spec(plugin) is None:
            pytest.skip(f"{plugin} is not installed: pip install -e '.[{extra}]'")


def launcher_overrides(*wanted: str) -> list[str]:
    """The launcher overrides of the documented command whose overrides include all of ``wanted``."""
    command = next(c for c in COMMANDS if set(wanted) <= set(c))
    return [o for o in command if re.match(r"^\+?hydra(/|\.)launcher", o)]


def test_the_launchers_section_shows_each_launcher():
    assert sorted(launcher_of(c) for c in COMMANDS) == sorted([*LAUNCHERS, "ray"])  # Ray local and cluster


@pytest.mark.parametrize("command", COMMANDS, ids=[f"{n}-{launcher_of(c)}" for n, c in enumerate(COMMANDS)])
def test_a_documented_launcher_command_composes(command):
    launcher = launcher_of(command)
    skip_unless_installed(launcher)
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        parser = OverridesParser.create(config_loader=GlobalHydra.instance().config_loader())
        first_job = BasicSweeper.split_arguments(parser.parse_overrides(command), None)[0][0]
        cfg = hydra_compose(config_name="config", overrides=first_job, return_hydra_config=True)
    GlobalHydra.instance().clear()
    assert cfg.hydra.launcher._target_.endswith(f".{LAUNCHERS[launcher]}")
    if launcher == "ray":
        # the plugin sets a local instance's object-store size unless the command gives one, and Ray refuses
        # any when it joins a running cluster
        init = OmegaConf.to_container(cfg.hydra.launcher.ray.init)
        init.setdefault("object_store_memory", 78643200)
        assert (init["object_store_memory"] is None) == (init["address"] not in (None, "local"))


def sweep_runs_and_reports(tmp_path, *launcher: str, env: dict[str, str] | None = None) -> None:
    """The tiny sweep (two jobs, learned and rule-based) through ``launcher``: each job's result is ok and
    the report of the sweep folder shows both jobs, complete."""
    sweep = tmp_path / "sweep"
    run_sweep(sweep, "+experiment=sgl_rate", *SGL_SWEEP, "seed=0", *launcher, env=env)
    for job in ("0", "1"):
        result = json.loads((sweep / job / "result.json").read_text())
        assert result["status"] == "ok", result.get("error")
    summary = make_report(sweep, tmp_path / "report")
    assert summary["problems"] == [] and summary["experiments"] == ["sgl_rate"]
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Every planned job finished with status ok." in text and "(2 jobs)" in text
    assert "| sgl.fixed_rate_mbps | hicms | ncms |" in text and "\n| 60 | " in text


@pytest.mark.slow
def test_a_sweep_runs_on_a_local_ray_instance(tmp_path):
    skip_unless_installed("ray")
    temp = tempfile.mkdtemp(prefix="ray-")  # a short path: Ray's sockets live below it
    try:
        overrides = launcher_overrides("hydra/launcher=ray", "hydra.launcher.ray.init.address=local")
        sweep_runs_and_reports(
            tmp_path, *overrides, f"+hydra.launcher.ray.init._temp_dir={temp}", env=RAY_ENV
        )
    finally:
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_a_sweep_runs_through_submitit_locally(tmp_path):
    skip_unless_installed("submitit_local")
    sweep_runs_and_reports(tmp_path, *launcher_overrides("hydra/launcher=submitit_local"))
