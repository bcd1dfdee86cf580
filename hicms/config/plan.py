"""The contact plan's configuration: domains and their constellations, missions' classes, the scenario, the
ground network, time, geometry and the link models."""

from __future__ import annotations

import dataclasses
import functools
import typing
from dataclasses import dataclass
from typing import Any

from omegaconf import OmegaConf

from hicms.config.base import (
    CONF_DIR,
    EPOCH_YEARS,
    MAX_ALTITUDE_KM,
    MISSION_TYPES,
    ConfigError,
    build,
    require,
    resolve_data_path,
    shipped,
    to_container,
)
from hicms.physics.links import LinkBudget, SglChannel

# a Walker pattern's settings: a TLE domain leaves them at conf/domain_base/domain.yaml's values
WALKER_ONLY = (
    *("altitude_km", "inclination_deg", "phasing"),
    *("raan_spread_deg", "raan_offset_deg", "eccentricity", "arg_perigee_deg"),
)


@dataclass
class ConstellationConfig:
    """Orbits of one domain: a Walker pattern, or a TLE file that hicms organises into a +Grid
    (hicms.network.constellation: planes from RAAN, orbital order, spares and off-shell satellites left out)."""

    # the values a domain file leaves out: conf/domain_base/domain.yaml (which says what each key means)
    planes: int | None
    sats_per_plane: int | None
    altitude_km: float
    inclination_deg: float
    source: str
    pattern: str | None
    phasing: int
    raan_spread_deg: float | None
    raan_offset_deg: float
    eccentricity: float
    arg_perigee_deg: float
    tle_file: str | None
    shell_tolerance_km: float
    shell_tolerance_deg: float
    stale_days: float
    max_age_days: float

    @property
    def n_sats(self) -> int:
        if self.planes is None or self.sats_per_plane is None:
            raise ConfigError(
                f"constellation.tle_file={self.tle_file!r}: its size is known once its plan is built "
                "(use the plan's domains)"
            )
        return self.planes * self.sats_per_plane

    def validate(self, path: str) -> None:
        require(self.source in ("walker", "tle"), f"{path}.source", self.source, "must be 'walker' or 'tle'")
        require(
            self.pattern in (None, "delta", "star"),
            f"{path}.pattern",
            self.pattern,
            "must be 'delta', 'star' or null (a TLE file's is detected)",
        )
        for key in ("planes", "sats_per_plane"):
            value = getattr(self, key)
            if value is None:
                require(
                    self.source == "tle", f"{path}.{key}", value, "a Walker pattern needs a positive count"
                )
            else:
                require(value > 0, f"{path}.{key}", value, "must be a positive count")
        if self.source == "tle":
            require(self.tle_file is not None, f"{path}.tle_file", self.tle_file, "a TLE domain needs a file")
            require(
                self.shell_tolerance_km > 0,
                f"{path}.shell_tolerance_km",
                self.shell_tolerance_km,
                "must be > 0",
            )
            require(
                self.shell_tolerance_deg > 0,
                f"{path}.shell_tolerance_deg",
                self.shell_tolerance_deg,
                "must be > 0",
            )
            require(
                0 < self.stale_days <= self.max_age_days,
                f"{path}.stale_days",
                self.stale_days,
                f"must lie in (0, max_age_days={self.max_age_days}]",
            )
            for key, unset in _walker_unset().items():
                require(
                    getattr(self, key) == unset,
                    f"{path}.{key}",
                    getattr(self, key),
                    "a Walker setting, and a TLE domain's orbits and phasing come from its file: swap the whole "
                    "domain (domain@scenario.domains.<KEY>=<your TLE domain file>) rather than set source: tle",
                )
            return
        require(
            self.tle_file is None,
            f"{path}.tle_file",
            self.tle_file,
            "a Walker domain flies no TLE file: set source: tle to fly it",
        )
        require(
            0 < self.altitude_km <= MAX_ALTITUDE_KM,
            f"{path}.altitude_km",
            self.altitude_km,
            f"must lie in (0, {MAX_ALTITUDE_KM:.0f}] km (an Earth orbit; GEO is at 35786 km)",
        )
        require(
            0.0 <= self.inclination_deg <= 180.0,
            f"{path}.inclination_deg",
            self.inclination_deg,
            "must lie in [0, 180]",
        )
        require(
            0.0 <= self.eccentricity < 1.0, f"{path}.eccentricity", self.eccentricity, "must lie in [0, 1)"
        )
        require(
            0 <= self.phasing < max(self.planes, 1),
            f"{path}.phasing",
            self.phasing,
            f"Walker phasing F must lie in [0, planes-1={self.planes - 1}]",
        )

    def filled_from(self, flown: ConstellationConfig) -> ConstellationConfig:
        """This configuration with what a plan detects (a TLE file's planes, sizes, pattern and phasing; a
        Walker pattern's default delta) taken from ``flown``: equal to ``flown`` if that plan flew it."""
        return dataclasses.replace(
            self,
            planes=self.planes if self.planes is not None else flown.planes,
            sats_per_plane=self.sats_per_plane if self.sats_per_plane is not None else flown.sats_per_plane,
            pattern=self.pattern if self.pattern is not None else flown.pattern,
            phasing=flown.phasing if self.source == "tle" else self.phasing,
        )

    def walker_raan_spread_deg(self) -> float:
        if self.raan_spread_deg is not None:
            return self.raan_spread_deg
        return 180.0 if self.pattern == "star" else 360.0


def base_constellation(**changes: Any) -> ConstellationConfig:
    """A constellation at the values a domain file leaves out (conf/domain_base/domain.yaml) with
    ``changes``, validated: what ``python -m hicms.tle`` organises a file under."""
    return shipped(ConstellationConfig, "domain_base/domain.yaml", "constellation", **changes)


@functools.cache
def _walker_unset() -> dict[str, Any]:
    """The Walker keys' values where a domain file leaves them out, which a TLE domain must keep."""
    node = to_container(OmegaConf.load(CONF_DIR / "domain_base" / "domain.yaml"))["constellation"]
    return {key: node[key] for key in WALKER_ONLY}


@dataclass
class MissionConfig:
    """A domain's common missions (paper's "Major simulation parameters")."""

    common_total: int
    volume_gbit: float
    survival_slots: int

    def validate(self, path: str) -> None:
        require(self.common_total >= 0, f"{path}.common_total", self.common_total, "must be >= 0")
        require(self.volume_gbit > 0, f"{path}.volume_gbit", self.volume_gbit, "must be > 0")
        require(self.survival_slots > 0, f"{path}.survival_slots", self.survival_slots, "must be > 0")


@dataclass
class DomainConfig:
    name: str
    mission_type: str
    constellation: ConstellationConfig
    missions: MissionConfig
    resembles: str
    source_note: str

    def validate(self, path: str) -> None:
        require(
            self.mission_type in MISSION_TYPES,
            f"{path}.mission_type",
            self.mission_type,
            f"must be one of {MISSION_TYPES}",
        )


@dataclass
class ScenarioConfig:
    name: str
    domains: dict[str, DomainConfig]
    # explicit auxiliary-domain pairs [[A, B], ...]; null = all others for K <= 3, a ring of two for K > 3
    auxiliary_pairs: list[list[str]] | None
    description: str
    # slot 0 of this scenario: an ISO 8601 date-time, or "tle" for its TLEs' epoch (the latest element set,
    # floored to the minute); null = "tle" when a domain flies a TLE file, else time.epoch_utc
    epoch_utc: str | None

    @property
    def flies_tles(self) -> bool:
        return any(d.constellation.source == "tle" for d in self.domains.values())

    def validate(self, path: str) -> None:
        if self.epoch_utc is not None and self.epoch_utc != "tle":
            check_epoch(f"{path}.epoch_utc", self.epoch_utc)
        require(
            self.epoch_utc != "tle" or self.flies_tles,
            f"{path}.epoch_utc",
            self.epoch_utc,
            "no domain of this scenario flies a TLE file: give a date-time or null",
        )
        require(
            len(self.domains) >= 2,
            f"{path}.domains",
            list(self.domains),
            "a cross-domain scenario needs at least two domains",
        )
        names = [d.name for d in self.domains.values()]
        require(len(set(names)) == len(names), f"{path}.domains", names, "domain names must be unique")
        for pair in self.auxiliary_pairs or []:
            require(
                len(pair) == 2 and pair[0] != pair[1],
                f"{path}.auxiliary_pairs",
                pair,
                "each pair names two different domains",
            )
            for name in pair:
                require(
                    name in names,
                    f"{path}.auxiliary_pairs",
                    pair,
                    f"unknown domain name {name!r} (domains: {names})",
                )


@dataclass
class StationConfig:
    name: str
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    # where the coordinates come from ("" where a stations file has no source column)
    source: str

    def validate(self, path: str) -> None:
        def key(name: str) -> str:
            return f"{path}.{name}" if path else name

        require(self.name.strip() != "", key("name"), self.name, "a station needs a name")
        require(
            -90.0 <= self.latitude_deg <= 90.0,
            key("latitude_deg"),
            self.latitude_deg,
            "must lie in [-90, 90]",
        )
        require(
            -180.0 <= self.longitude_deg <= 360.0,
            key("longitude_deg"),
            self.longitude_deg,
            "must lie in [-180, 360]",
        )
        # metres above the WGS84 ellipsoid: from below the Dead Sea shore (-430 m) to above Everest (8849 m)
        require(
            -500.0 <= self.altitude_m <= 9000.0,
            key("altitude_m"),
            self.altitude_m,
            "must lie in [-500, 9000] (metres above the WGS84 ellipsoid, not km)",
        )


@dataclass
class GroundConfig:
    name: str
    # CSV (name, latitude_deg, longitude_deg, altitude_m, source), relative to hicms/data; or stations inline
    stations_file: str | None
    stations: list[StationConfig]
    # antennas per station usable at once in one slot; null = unlimited (the paper sets none)
    antennas_per_station: int | None
    # a stations file's columns: these, and optionally "source"
    STATION_COLUMNS: typing.ClassVar[tuple[str, ...]] = (
        "name",
        "latitude_deg",
        "longitude_deg",
        "altitude_m",
    )

    def validate(self, path: str) -> None:
        require(
            self.stations_file is not None or len(self.stations) > 0,
            f"{path}.stations",
            self.stations,
            "give stations_file or a non-empty stations list",
        )
        repeat = self._repeated_name(self.stations)
        if repeat is not None:
            first, again = repeat
            raise ConfigError(
                f"{path}.stations[{again}].name={self.stations[again].name!r}: station names must be unique "
                f"(also {path}.stations[{first}])"
            )
        if self.antennas_per_station is not None:
            require(
                self.antennas_per_station > 0,
                f"{path}.antennas_per_station",
                self.antennas_per_station,
                "must be a positive count or null",
            )

    @staticmethod
    def _repeated_name(stations: list[StationConfig]) -> tuple[int, int] | None:
        """Indices (first, repeat) of the first station name given twice, or None."""
        first: dict[str, int] = {}
        for i, station in enumerate(stations):
            if station.name in first:
                return first[station.name], i
            first[station.name] = i
        return None

    def resolved_stations(self, path: str) -> list[StationConfig]:
        """The stations, inline or read from ``stations_file``: a CSV whose header names STATION_COLUMNS (and
        optionally ``source``), then one station a row. Errors name the file, the line and the fault."""
        if self.stations:
            return self.stations
        import csv

        file = resolve_data_path(self.stations_file)
        require(file.is_file(), f"{path}.stations_file", self.stations_file, "file not found")
        known = (*self.STATION_COLUMNS, "source")

        def fail(line: int, why: str) -> typing.NoReturn:
            raise ConfigError(f"{path}.stations_file={self.stations_file!r}: {file}:{line}: {why}")

        try:
            with file.open(newline="", encoding="utf-8-sig") as fh:  # a spreadsheet's BOM is not a column
                reader = csv.DictReader(fh, skipinitialspace=True)
                header = list(reader.fieldnames or [])
                rows = [(reader.line_num, row) for row in reader]
        except (UnicodeDecodeError, csv.Error) as err:
            fail(1, f"not a readable CSV file ({err})")
        columns = f"the columns are {', '.join(self.STATION_COLUMNS)} and optionally source"
        if not header:
            fail(1, f"an empty file: a stations file starts with a header line ({columns})")
        missing = [c for c in self.STATION_COLUMNS if c not in header]
        if missing:
            fail(1, f"the header lacks column {missing[0]!r} ({columns})")
        unknown = [c for c in header if c not in known]
        if unknown:
            fail(1, f"the header names an unknown column {unknown[0]!r} ({columns})")
        repeated = [c for c in header if header.count(c) > 1]
        if repeated:
            fail(1, f"the header names column {repeated[0]!r} twice")
        if not rows:
            fail(1, "a header and no station: a ground network needs at least one")
        out = []
        for i, (line, row) in enumerate(rows):
            extra = row.pop(None, [])
            given = [v for v in row.values() if v is not None]
            if extra or len(given) < len(header):
                fail(line, f"row {i + 1} has {len(given) + len(extra)} fields, the header {len(header)}")
            data = {"source": "", **row}  # the source column is optional
            for column in ("latitude_deg", "longitude_deg", "altitude_m"):
                try:
                    if "_" in row[column]:  # float() reads "1_0" as 10
                        raise ValueError(row[column])
                    data[column] = float(row[column])
                except ValueError:
                    fail(line, f"station {row['name']!r}: {column}={row[column]!r}: not a number")
            try:
                out.append(build(StationConfig, data, ""))
            except ConfigError as err:
                fail(line, f"station {row['name']!r}: {err}")
        repeat = self._repeated_name(out)
        if repeat is not None:
            first, again = repeat
            fail(
                rows[again][0],
                f"station name {out[again].name!r} appears twice (first at line {rows[first][0]})",
            )
        return out


def check_epoch(key: str, text: str) -> None:
    from hicms.physics.time import parse_epoch_utc

    try:
        year = parse_epoch_utc(text).year
    except (ValueError, TypeError) as err:
        raise ConfigError(f"{key}={text!r}: not an ISO 8601 date-time (e.g. 2022-10-15T04:00:00Z)") from err
    require(
        EPOCH_YEARS[0] <= year <= EPOCH_YEARS[1],
        key,
        text,
        f"must lie in the years {EPOCH_YEARS[0]}-{EPOCH_YEARS[1]}, where the sun's almanac position holds",
    )


@dataclass
class TimeConfig:
    epoch_utc: str
    slot_s: float
    n_slots: int

    def validate(self, path: str) -> None:
        check_epoch(f"{path}.epoch_utc", self.epoch_utc)
        require(1.0 <= self.slot_s <= 86_400.0, f"{path}.slot_s", self.slot_s, "must lie in [1, 86400] s")
        require(
            0 < self.n_slots <= 100_000, f"{path}.n_slots", self.n_slots, "must be a count in [1, 100000]"
        )


@dataclass
class GeometryConfig:
    propagator: str  # kepler | j2 (secular J2 drift of RAAN, perigee and mean anomaly)
    elevation_mask_deg: float
    los_margin_km: float
    sunlight_substeps: int

    def validate(self, path: str) -> None:
        require(
            self.propagator in ("kepler", "j2"),
            f"{path}.propagator",
            self.propagator,
            "must be 'kepler' or 'j2'",
        )
        require(
            0.0 <= self.elevation_mask_deg < 90.0,
            f"{path}.elevation_mask_deg",
            self.elevation_mask_deg,
            "must lie in [0, 90): below 0 deg the Earth blocks the line of sight, and from 90 deg up no "
            "satellite is ever visible",
        )
        require(self.los_margin_km >= 0, f"{path}.los_margin_km", self.los_margin_km, "must be >= 0")
        require(
            self.sunlight_substeps >= 1, f"{path}.sunlight_substeps", self.sunlight_substeps, "must be >= 1"
        )


@dataclass(frozen=True)
class LinkConfig(LinkBudget):
    """``links.*``: the ISL/IDL budget, its fields those of
    ``hicms.physics.links.LinkBudget``, its values in conf/config.yaml."""

    def validate(self, path: str) -> None:
        for name in ("tx_power_w", "frequency_hz", "noise_temperature_k"):
            require(getattr(self, name) > 0, f"{path}.{name}", getattr(self, name), "must be > 0")
        require(self.margin_db >= 0, f"{path}.margin_db", self.margin_db, "a link margin must be >= 0 dB")
        require(
            self.ebn0_required_db >= -1.59,
            f"{path}.ebn0_required_db",
            self.ebn0_required_db,
            "must be >= -1.59 dB (the Shannon limit)",
        )
        require(
            0 < self.min_rate_mbps <= self.max_rate_mbps,
            f"{path}.min_rate_mbps",
            self.min_rate_mbps,
            "must be > 0 and <= max_rate_mbps",
        )


@dataclass(frozen=True)
class SglConfig(SglChannel):
    """``sgl.*``: the SGL rate model, its fields those of
    ``hicms.physics.links.SglChannel``, its values in conf/config.yaml
    (``model``: fixed | shannon)."""

    def validate(self, path: str) -> None:
        require(
            self.model in ("fixed", "shannon"), f"{path}.model", self.model, "must be 'fixed' or 'shannon'"
        )
        for name in ("fixed_rate_mbps", "tx_power_w", "frequency_hz", "bandwidth_hz", "noise_temperature_k"):
            require(getattr(self, name) > 0, f"{path}.{name}", getattr(self, name), "must be > 0")
        require(
            self.propagation_loss_db >= 0,
            f"{path}.propagation_loss_db",
            self.propagation_loss_db,
            "a loss must be >= 0 dB",
        )


@dataclass
class PlanConfig:
    """Everything the contact plan depends on."""

    scenario: ScenarioConfig
    ground: GroundConfig
    time: TimeConfig
    geometry: GeometryConfig
    links: LinkConfig
    sgl: SglConfig


def plan_config(cfg: Any) -> PlanConfig:
    """The contact-plan part of a composed configuration, validated."""
    keys = ("scenario", "ground", "time", "geometry", "links", "sgl")
    data = {k: to_container(cfg[k]) for k in keys if k in cfg}
    _check_domain_base(data.get("scenario"))
    return build(PlanConfig, data, "")


def _check_domain_base(scenario: Any) -> None:
    """A domain file that does not start from conf/domain_base/domain.yaml (one written for an older hicms)
    lacks the keys it leaves out: say how to take them, rather than name a key it should not set."""
    domains = scenario.get("domains") if isinstance(scenario, dict) else None
    if not isinstance(domains, dict):
        return
    base = to_container(OmegaConf.load(CONF_DIR / "domain_base" / "domain.yaml"))
    for key, domain in domains.items():
        if not isinstance(domain, dict) or not isinstance(domain.get("constellation"), dict):
            continue
        missing = [k for k in base["constellation"] if k not in domain["constellation"]]
        missing += [k for k in base if k != "constellation" and k not in domain]
        if missing:
            raise ConfigError(
                f"scenario.domains.{key}: its domain file leaves out {', '.join(missing)} without taking "
                "them from conf/domain_base/domain.yaml: start it with "
                "`defaults: [/domain_base/domain@_here_, _self_]`"
            )
