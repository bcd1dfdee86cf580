"""The environment's configuration: mission generation and priorities, the modes, resources, the env's
readings and faults."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from hicms.config.base import MISSION_TYPES, build, require, to_container
from hicms.version import IDENTITY_DEFAULTS, LEFT_TO_THE_CODE

PRIORITY_ATTRIBUTES = ("delay_tolerance", "arrival_rate", "data_volume")


@dataclass
class PriorityConfig:
    attribute_order: list[str]
    values: dict[str, dict[str, float]]

    def validate(self, path: str) -> None:
        require(
            sorted(self.attribute_order) == sorted(PRIORITY_ATTRIBUTES),
            f"{path}.attribute_order",
            self.attribute_order,
            f"must order exactly {PRIORITY_ATTRIBUTES}",
        )
        require(
            sorted(self.values) == sorted(MISSION_TYPES),
            f"{path}.values",
            sorted(self.values),
            f"needs values for exactly {MISSION_TYPES}",
        )
        for kind in MISSION_TYPES:
            got = self.values[kind]
            require(
                sorted(got) == sorted(PRIORITY_ATTRIBUTES),
                f"{path}.values.{kind}",
                got,
                f"needs exactly {PRIORITY_ATTRIBUTES}",
            )
            for name, value in got.items():
                require(
                    0.0 <= value < math.inf,
                    f"{path}.values.{kind}.{name}",
                    value,
                    "must be a finite number >= 0 (higher is more urgent)",
                )


@dataclass
class MissionGenConfig:
    generation: str  # poisson | exact
    priority: PriorityConfig

    def validate(self, path: str) -> None:
        require(
            self.generation in ("poisson", "exact"),
            f"{path}.generation",
            self.generation,
            "must be 'poisson' or 'exact'",
        )


@dataclass
class BurstConfig:
    enabled: bool
    share: float
    rate_per_sat_slot: float | None
    rate_on_top: bool
    survival_slots: int
    volume_gbit: float

    def validate(self, path: str) -> None:
        require(0.0 <= self.share <= 1.0, f"{path}.share", self.share, "a share must lie in [0, 1]")
        if self.rate_per_sat_slot is not None:
            require(
                self.rate_per_sat_slot >= 0,
                f"{path}.rate_per_sat_slot",
                self.rate_per_sat_slot,
                "a rate must be >= 0",
            )
        require(self.survival_slots > 0, f"{path}.survival_slots", self.survival_slots, "must be > 0")
        require(self.volume_gbit > 0, f"{path}.volume_gbit", self.volume_gbit, "must be > 0")


@dataclass
class ModeConfig:
    name: str
    burst: BurstConfig


@dataclass
class ResourceConfig:
    ncs_storage_gbit: float
    cs_storage_gbit: float
    ncs_battery_kj: float
    cs_battery_kj: float
    sgl_tx_power_w: float
    isl_tx_power_w: float
    rx_power_w: float
    nominal_power_w: float
    harvest_power_w: float
    depth_of_discharge: float
    initial_battery_fraction: float

    def validate(self, path: str) -> None:
        for name in ("ncs_storage_gbit", "cs_storage_gbit", "ncs_battery_kj", "cs_battery_kj"):
            require(getattr(self, name) > 0, f"{path}.{name}", getattr(self, name), "a capacity must be > 0")
        for name in ("sgl_tx_power_w", "isl_tx_power_w", "rx_power_w", "nominal_power_w", "harvest_power_w"):
            require(getattr(self, name) >= 0, f"{path}.{name}", getattr(self, name), "a power must be >= 0")
        require(
            0.0 < self.depth_of_discharge <= 1.0,
            f"{path}.depth_of_discharge",
            self.depth_of_discharge,
            "must lie in (0, 1]",
        )
        require(
            0.0 <= self.initial_battery_fraction <= 1.0,
            f"{path}.initial_battery_fraction",
            self.initial_battery_fraction,
            "must lie in [0, 1]",
        )

    def check_volume_fits(
        self, key: str, volume_gbit: float, domain: str, has_cs: bool, has_ncs: bool
    ) -> None:
        """Refuse a mission volume above the storage of a satellite of ``domain`` that it may arise on (the
        domain holds cross-domain satellites if ``has_cs``, others if ``has_ncs``): each such mission would be
        dropped on arrival (eq. Storage)."""
        stores = [(self.ncs_storage_gbit, "non-cross-domain")] if has_ncs else []
        stores += [(self.cs_storage_gbit, "cross-domain")] if has_cs else []
        storage, kind = min(stores)
        require(
            volume_gbit <= storage,
            key,
            volume_gbit,
            f"must be <= {storage:g} Gbit, the storage of domain {domain}'s {kind} satellites (NCS: "
            f"resources.ncs_storage_gbit={self.ncs_storage_gbit:g}, CS: resources.cs_storage_gbit="
            f"{self.cs_storage_gbit:g}): a larger mission is dropped on arrival",
        )


ACTION_STRUCTURES = ("hierarchical", "independent", "direct", "flat")


TMS_STATES = ("mean", "own_and_mean")
REWARDS = ("individual", "team")
RELAY_CREDITS = ("unconditional", "none", "same_slot", "store_forward")
TMS_AUX_WHEN = ("always", "no_station")
OBSERVATIONS = ("paper", "lookahead", "station_state", "route")


@dataclass
class EnvConfig:
    """``env.*``: the env's readings of the paper; each key's meaning and value are in conf/config.yaml."""

    batch_size: int
    action_structure: str
    reward_scale_gbit: float
    check_actions: bool
    tms_state: str
    reward: str
    relay_credit: str
    tms_aux_when: str
    observation: str

    def validate(self, path: str) -> None:
        require(self.batch_size > 0, f"{path}.batch_size", self.batch_size, "must be a positive count")
        require(
            self.action_structure in ACTION_STRUCTURES,
            f"{path}.action_structure",
            self.action_structure,
            f"must be one of {ACTION_STRUCTURES}",
        )
        require(
            self.reward_scale_gbit > 0, f"{path}.reward_scale_gbit", self.reward_scale_gbit, "must be > 0"
        )
        require(
            self.tms_state in TMS_STATES, f"{path}.tms_state", self.tms_state, f"must be one of {TMS_STATES}"
        )
        require(self.reward in REWARDS, f"{path}.reward", self.reward, f"must be one of {REWARDS}")
        require(
            self.relay_credit in RELAY_CREDITS,
            f"{path}.relay_credit",
            self.relay_credit,
            f"must be one of {RELAY_CREDITS}",
        )
        require(
            self.observation in OBSERVATIONS,
            f"{path}.observation",
            self.observation,
            f"must be one of {OBSERVATIONS}",
        )
        require(
            self.tms_aux_when in TMS_AUX_WHEN,
            f"{path}.tms_aux_when",
            self.tms_aux_when,
            f"must be one of {TMS_AUX_WHEN}",
        )


@dataclass
class OutageConfig:
    """A two-state (up / down) Markov process per element and slot: up spells last ``mean_up_h`` hours and
    down spells ``mean_down_min`` minutes on average (geometric in slots); ``mean_up_h = 0`` never fails."""

    mean_up_h: float
    mean_down_min: float

    def validate(self, path: str) -> None:
        require(self.mean_up_h >= 0, f"{path}.mean_up_h", self.mean_up_h, "must be >= 0 (0: never fails)")
        require(self.mean_down_min > 0, f"{path}.mean_down_min", self.mean_down_min, "must be > 0 minutes")


@dataclass
class RainConfig:
    """Rain fade per station: a two-state (clear / rain) Markov process per slot; while it rains the station's
    SGL rates are multiplied by ``rate_factor``; ``mean_clear_h = 0`` never rains."""

    mean_clear_h: float
    mean_rain_min: float
    rate_factor: float

    def validate(self, path: str) -> None:
        require(
            self.mean_clear_h >= 0, f"{path}.mean_clear_h", self.mean_clear_h, "must be >= 0 (0: no rain)"
        )
        require(self.mean_rain_min > 0, f"{path}.mean_rain_min", self.mean_rain_min, "must be > 0 minutes")
        require(0 < self.rate_factor <= 1, f"{path}.rate_factor", self.rate_factor, "must lie in (0, 1]")


@dataclass
class FaultConfig:
    """``faults.*`` (conf/faults/, docs/model.md "Faults"): per-episode link outages, rain fade, station
    outages and satellite safe mode, drawn from each episode's own stream. ``intensity`` multiplies every
    onset rate (failures and rain), so 0 is the fault-free network and one preset spans a range of points."""

    name: str
    intensity: float
    isl: OutageConfig
    idl: OutageConfig
    station: OutageConfig
    safe_mode: OutageConfig
    rain: RainConfig

    def validate(self, path: str) -> None:
        require(self.intensity >= 0, f"{path}.intensity", self.intensity, "must be >= 0 (0: no faults)")

    def check_slot_length(self, slot_s: float) -> None:
        """Each process as a two-state chain per slot of ``time.slot_s`` (docs/model.md, "Faults"): its spells
        last at least one slot and at most one starts a slot, or no chain has the configured means."""
        if not self.active:
            return
        processes = [(n, o.mean_down_min, o.mean_up_h) for n, o in self.outages().items()]
        processes.append(("rain", self.rain.mean_rain_min, self.rain.mean_clear_h))
        for name, down_min, up_h in processes:
            if up_h == 0:  # never starts
                continue
            down_key, up_key = (
                ("mean_rain_min", "mean_clear_h") if name == "rain" else ("mean_down_min", "mean_up_h")
            )
            require(
                down_min * 60.0 >= slot_s,
                f"faults.{name}.{down_key}",
                down_min,
                f"must be at least one slot (time.slot_s={slot_s:g} s: {slot_s / 60.0:g} min)",
            )
            most = up_h * 3600.0 / slot_s
            require(
                self.intensity <= most,
                "faults.intensity",
                self.intensity,
                f"must be <= {most:g}: with faults.{name}.{up_key}={up_h:g} h and time.slot_s={slot_s:g} s a "
                "larger one starts more than one spell a slot",
            )

    def outages(self) -> dict[str, OutageConfig]:
        return {"isl": self.isl, "idl": self.idl, "station": self.station, "safe_mode": self.safe_mode}

    @property
    def active(self) -> bool:
        """Whether any fault can happen: an inactive model leaves every episode exactly fault-free."""
        onsets = [o.mean_up_h for o in self.outages().values()]
        return self.intensity > 0 and any(h > 0 for h in [*onsets, self.rain.mean_clear_h])


def faults_active(node: Any) -> bool:
    """Whether a composed ``faults`` section (a mapping, or None where the key is absent) can fault."""
    return node is not None and build(FaultConfig, node, "faults").active


def without_unchanging(node: dict[str, Any]) -> dict[str, Any]:
    """``node``, a configuration as nested mappings (changed in place and returned), without what changes no
    result and older records lack: keys at the value that reproduces the behaviour from before they existed
    (``IDENTITY_DEFAULTS``), the domain keys older domain files left to the code (``LEFT_TO_THE_CODE``) and
    an inactive ``faults`` section (the fault-free network). Job identities,
    checkpoint identities and the report's problems all compare configurations through it."""
    for key, legacy in IDENTITY_DEFAULTS.items():
        *parents, last = key.split(".")
        sub: Any = node
        for part in parents:
            sub = sub.get(part) if isinstance(sub, dict) else None
        if isinstance(sub, dict) and last in sub and sub[last] == legacy:
            del sub[last]
    _without_written_out_domain_keys(node.get("scenario"))
    if not faults_active(node.get("faults")):
        node.pop("faults", None)
    return node


def _without_written_out_domain_keys(scenario: Any) -> None:
    """``LEFT_TO_THE_CODE``: a domain's keys that older domain files left out, at the values they then took."""
    if not isinstance(scenario, dict) or not isinstance(scenario.get("domains"), dict):
        return
    for domain in scenario["domains"].values():
        con = domain.get("constellation") if isinstance(domain, dict) else None
        if not isinstance(con, dict):
            continue
        for key, legacy in LEFT_TO_THE_CODE.get(con.get("source"), {}).items():
            if key in con and con[key] == legacy:
                del con[key]


@dataclass
class EnvSetup:
    """Everything the environment depends on beyond the contact plan."""

    missions: MissionGenConfig
    mode: ModeConfig
    resources: ResourceConfig
    env: EnvConfig
    faults: FaultConfig


def env_setup(cfg: Any) -> EnvSetup:
    """The environment part of a composed configuration, validated."""
    keys = ("missions", "mode", "resources", "env", "faults")
    return build(EnvSetup, {k: to_container(cfg[k]) for k in keys if k in cfg}, "")
