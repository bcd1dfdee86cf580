"""Bad scenario input fails before any work with a ConfigError that names the key path and the value."""

from __future__ import annotations

import re

import pytest
from conftest import plan_error
from omegaconf import OmegaConf

from hicms.config import ConfigError, compose, env_setup, integer_key

D1 = "scenario.domains.D1.constellation"


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ([f"{D1}.altitude_km=-5"], f"{D1}.altitude_km=-5.0: must lie in (0, 100000] km"),
        ([f"{D1}.altitude_km=0"], f"{D1}.altitude_km=0.0: must lie in (0, 100000] km"),
        ([f"{D1}.planes=0"], f"{D1}.planes=0: must be a positive count"),
        ([f"{D1}.sats_per_plane=-2"], f"{D1}.sats_per_plane=-2: must be a positive count"),
        (
            ["scenario.domains.D2.constellation.inclination_deg=190"],
            "scenario.domains.D2.constellation.inclination_deg=190.0: must lie in [0, 180]",
        ),
        (
            ["scenario.domains.D2.constellation.inclination_deg=-0.5"],
            "scenario.domains.D2.constellation.inclination_deg=-0.5: must lie in [0, 180]",
        ),
        (
            [f"{D1}.altitude_km=50"],
            f"{D1}.altitude_km: perigee altitude 50.0 km is not above geometry.los_margin_km=80.0",
        ),
        (
            [f"{D1}.altitude_km=500", "geometry.los_margin_km=600"],
            f"{D1}.altitude_km: perigee altitude 500.0 km is not above geometry.los_margin_km=600.0",
        ),
        (
            ["scenario=k4_gps_tle", "scenario.domains.D4.constellation.planes=5"],
            "scenario.domains.D4.constellation.tle_file='tle/gps.tle' at epoch 2025-11-21T20:16:00Z: planes=5 "
            "puts satellites up to",
        ),
        (
            ["scenario.auxiliary_pairs=[[D1,D9]]"],
            "scenario.auxiliary_pairs=['D1', 'D9']: unknown domain name 'D9'",
        ),
        ([f"+{D1}.altitude=700"], f"{D1}.altitude: unknown key"),
        (
            [
                "ground.stations_file=null",
                "ground.stations=[{name:Nowhere,latitude_deg:95.0,longitude_deg:0.0,altitude_m:0.0,source:x}]",
            ],
            "ground.stations[0].latitude_deg=95.0: must lie in [-90, 90]",
        ),
        (
            ["~scenario.domains.D2", "~scenario.domains.D3"],
            "scenario.domains=['D1']: a cross-domain scenario needs at least two domains",
        ),
        (
            ["scenario=k4", "scenario.auxiliary_pairs=[[D1,D2],[D1,D3],[D1,D4]]"],
            "scenario.auxiliary_pairs: domain 'D1' has 3 auxiliary domains",
        ),
    ],
)
def test_bad_input_names_the_key_and_value(overrides, message):
    assert message in plan_error(overrides)


def test_station_file_with_a_bad_latitude(tmp_path):
    csv = tmp_path / "stations.csv"
    csv.write_text("name,latitude_deg,longitude_deg,altitude_m\nPole,-91.5,0.0,0.0\n")
    message = plan_error([f"ground.stations_file={csv}"])
    assert (
        message
        == f"ground.stations_file={str(csv)!r}: {csv}:2: station 'Pole': latitude_deg=-91.5: must lie in [-90, 90]"
    )


def test_config_error_is_a_value_error():
    # callers that do not know hicms still catch it
    assert issubclass(ConfigError, ValueError)


@pytest.mark.parametrize(
    ("key", "value", "minimum", "message"),
    [
        ("eval.episodes", 2.5, 1, "eval.episodes=2.5: expected an integer"),
        ("eval.episodes", 0, 1, "eval.episodes=0: must be a positive count"),
        ("train.envs", "four", 1, "train.envs='four': expected an integer"),
        ("seed", -1, 0, "seed=-1: must be >= 0"),
        ("seed", True, 0, "seed=True: expected an integer"),
    ],
)
def test_run_settings_are_checked_not_truncated(key, value, minimum, message):
    cfg = compose()
    OmegaConf.update(cfg, key, value)
    with pytest.raises(ConfigError, match=re.escape(message)):
        integer_key(cfg, key, minimum=minimum)


def test_an_integer_setting_reads_a_whole_float_as_its_integer():
    # the rule job identities rely on: 3.0 is the job 3, in the typed sections and in run settings alike
    cfg = compose(["mode=burst", "mode.burst.survival_slots=3.0", "eval.episodes=2.0"])
    assert integer_key(cfg, "eval.episodes", minimum=1) == 2
    assert type(integer_key(cfg, "eval.episodes")) is int
    assert env_setup(cfg).mode.burst.survival_slots == 3
    assert type(env_setup(cfg).mode.burst.survival_slots) is int


def test_the_shipped_files_are_the_one_place_of_every_value():
    """The typed sections of the plan, the env, the physics and the run declare no values: conf/ holds each
    one (a domain's optional keys in conf/domain_base/domain.yaml), so a value cannot differ between the code
    and what a run composes; a key missing from a configuration is named, not filled in."""
    import dataclasses

    from hicms.algorithms.a2c import A2CConfig
    from hicms.bound.program import BoundConfig
    from hicms.config import (
        BurstConfig,
        ConstellationConfig,
        DomainConfig,
        EnvConfig,
        EnvSetup,
        FaultConfig,
        GeometryConfig,
        GroundConfig,
        MissionGenConfig,
        ModeConfig,
        OutageConfig,
        PlanConfig,
        PriorityConfig,
        RainConfig,
        ResourceConfig,
        ScenarioConfig,
        StationConfig,
        TimeConfig,
        plan_config,
    )
    from hicms.experiment import ExperimentConfig
    from hicms.physics.links import LinkBudget, SglChannel
    from hicms.physics.orbits import WalkerPattern
    from hicms.run_config import EvalConfig, ExportConfig, LoggerConfig, RootConfig, TrainConfig

    sections = (
        LinkBudget, SglChannel, TimeConfig, GeometryConfig, PlanConfig, PriorityConfig, MissionGenConfig,
        BurstConfig, ModeConfig, ResourceConfig, EnvConfig, OutageConfig, RainConfig, FaultConfig, EnvSetup,
        A2CConfig, TrainConfig, EvalConfig, RootConfig, ExportConfig, BoundConfig, LoggerConfig,
        ScenarioConfig, DomainConfig, ConstellationConfig, WalkerPattern, GroundConfig, StationConfig,
        ExperimentConfig,
    )  # fmt: skip
    for cls in sections:
        with_values = [f.name for f in dataclasses.fields(cls) if f.default is not dataclasses.MISSING]
        with_values += [
            f.name for f in dataclasses.fields(cls) if f.default_factory is not dataclasses.MISSING
        ]
        assert not with_values, f"{cls.__name__} declares values for {with_values}"
    cfg = compose([])
    del cfg.time.n_slots
    with pytest.raises(ConfigError, match=r"^time\.n_slots: missing required key$"):
        plan_config(cfg)
    cfg = compose([])
    del cfg.scenario.domains.D2.missions.survival_slots
    with pytest.raises(
        ConfigError, match=r"^scenario\.domains\.D2\.missions\.survival_slots: missing required key$"
    ):
        plan_config(cfg)
    cfg = compose([])
    del cfg.env.relay_credit
    with pytest.raises(ConfigError, match=r"^env\.relay_credit: missing required key$"):
        env_setup(cfg)
