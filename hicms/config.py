"""Typed, validated views of the Hydra configuration.

Hydra composes plain YAML; these dataclasses turn a composed node into checked values, so a typo or a bad value
fails before any work starts with an error that names the key path and the value.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import types
import typing
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

from hicms.errors import HicmsError
from hicms.physics.links import LinkBudget, SglChannel

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
DATA_DIR = Path(__file__).resolve().parent / "data"
MISSION_TYPES = ("CM", "OM", "NM")
MAX_ALTITUDE_KM = 100_000.0
# the sun's almanac formula (hicms.physics.sun) holds to about 0.01 deg within these years
EPOCH_YEARS = (1950, 2100)


class ConfigError(HicmsError):
    """A configuration value that cannot be used; the message names the key path and the value."""


def resolve_data_path(name: str) -> Path:
    """A path as given if it exists (absolute or from the working directory), else under hicms/data."""
    path = Path(name)
    if path.is_absolute() or path.exists():
        return path
    return DATA_DIR / path


def file_digest(name: str) -> str | None:
    """The SHA-256 of an input file's contents (found as ``resolve_data_path`` finds it), None when there is no
    such file (the step that reads it names it): identities hold a file by its contents, not its path."""
    path = resolve_data_path(name)
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else None


def require(ok: bool, path: str, value: Any, why: str) -> None:
    if not ok:
        raise ConfigError(f"{path}={value!r}: {why}")


def integer_key(cfg: Any, key: str, minimum: int | None = None) -> int:
    """An integer setting read from the composed configuration by its dotted ``key``, checked the way typed
    sections are (a whole float is its integer; ``2.5`` or ``"two"`` is an error naming the key), so that
    untyped run settings (seeds, episode counts) are never silently truncated by ``int()``."""
    value = OmegaConf.select(cfg, key, default=None)
    if value is None:
        raise ConfigError(f"{key}: missing required key")
    number = _coerce(int, value, key)
    if minimum is not None:
        require(
            number >= minimum,
            key,
            value,
            "must be a positive count" if minimum == 1 else f"must be >= {minimum}",
        )
    return number


def to_container(node: Any) -> Any:
    if isinstance(node, DictConfig | ListConfig):
        return OmegaConf.to_container(node, resolve=True)
    return node


def build(cls: type, data: Any, path: str):
    """Instantiate dataclass ``cls`` from a mapping, recursively; unknown or missing keys are errors."""
    data = to_container(data)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}={data!r}: expected a mapping for {cls.__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ConfigError(f"{path}.{unknown[0]}: unknown key (known: {', '.join(sorted(names))})")
    kwargs = {}
    for f in dataclasses.fields(cls):
        sub = f"{path}.{f.name}" if path else f.name
        if f.name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"{sub}: missing required key")
            continue
        kwargs[f.name] = _coerce(hints[f.name], data[f.name], sub)
    obj = cls(**kwargs)
    check = getattr(obj, "validate", None)
    if check is not None:
        check(path)
    return obj


def _coerce(hint: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        hint = next(a for a in args if a is not type(None))
        return _coerce(hint, value, path)
    if dataclasses.is_dataclass(hint):
        return build(hint, value, path)
    if origin is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{path}={value!r}: expected a mapping")
        return {k: _coerce(args[1], v, f"{path}.{k}") for k, v in value.items()}
    if origin in (list, tuple):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{path}={value!r}: expected a list")
        return [_coerce(args[0], v, f"{path}[{i}]") for i, v in enumerate(value)] if args else list(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}={value!r}: expected a number")
        if not math.isfinite(value):
            raise ConfigError(f"{path}={value!r}: expected a finite number")
        return float(value)
    if hint is int:
        # a whole float is its integer (``3.0`` from a sweep's arithmetic or a YAML file); job identities
        # rely on it (hicms.experiment.identity._canonical)
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}={value!r}: expected an integer")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}={value!r}: expected true or false")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}={value!r}: expected a string")
        return value
    return value


@dataclass
class ConstellationConfig:
    """Orbits of one domain: a Walker pattern, or a TLE file that hicms organises into a +Grid
    (hicms.network.constellation: planes from RAAN, orbital order, spares and off-shell satellites left out)."""

    # Walker: required; TLE: null = detected from the file
    planes: int | None = None
    sats_per_plane: int | None = None
    altitude_km: float = 0.0
    inclination_deg: float = 0.0
    source: str = "walker"  # walker | tle
    # delta | star (star: RAAN spread 180 deg and no ISLs across the seam); null = delta for a Walker pattern,
    # detected from the planes' RAANs for a TLE file
    pattern: str | None = None
    phasing: int = 0
    raan_spread_deg: float | None = None
    raan_offset_deg: float = 0.0
    eccentricity: float = 0.0
    arg_perigee_deg: float = 0.0
    tle_file: str | None = None
    # a TLE domain's shell: the densest band of mean altitude this wide either side, and this close to its
    # median inclination
    shell_tolerance_km: float = 10.0
    shell_tolerance_deg: float = 3.0
    # a TLE this many days from the scenario epoch is warned of, past max_age_days left out (a file with none
    # left is refused; sgp4 drifts by about a km a day in LEO)
    stale_days: float = 14.0
    max_age_days: float = 365.0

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
            walker_only = {
                "altitude_km": 0.0,
                "inclination_deg": 0.0,
                "phasing": 0,
                "raan_spread_deg": None,
                "raan_offset_deg": 0.0,
                "eccentricity": 0.0,
                "arg_perigee_deg": 0.0,
            }
            for key, unset in walker_only.items():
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
    resembles: str = ""
    source_note: str = ""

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
    auxiliary_pairs: list[list[str]] | None = None
    description: str = ""
    # slot 0 of this scenario: an ISO 8601 date-time, or "tle" for its TLEs' epoch (the latest element set,
    # floored to the minute); null = "tle" when a domain flies a TLE file, else time.epoch_utc
    epoch_utc: str | None = None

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
    altitude_m: float = 0.0
    source: str = ""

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
    stations_file: str | None = None
    stations: list[StationConfig] = field(default_factory=list)
    # antennas per station usable at once in one slot; null = unlimited (the paper sets none)
    antennas_per_station: int | None = None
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
            data = dict(row)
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
    epoch_utc: str = "2022-10-15T04:00:00Z"
    slot_s: float = 100.0
    n_slots: int = 216

    def validate(self, path: str) -> None:
        check_epoch(f"{path}.epoch_utc", self.epoch_utc)
        require(1.0 <= self.slot_s <= 86_400.0, f"{path}.slot_s", self.slot_s, "must lie in [1, 86400] s")
        require(
            0 < self.n_slots <= 100_000, f"{path}.n_slots", self.n_slots, "must be a count in [1, 100000]"
        )


@dataclass
class GeometryConfig:
    propagator: str = "j2"  # kepler | j2 (secular J2 drift of RAAN, perigee and mean anomaly)
    elevation_mask_deg: float = 10.0
    los_margin_km: float = 80.0
    sunlight_substeps: int = 10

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
    """``links.*``: the ISL/IDL budget, its fields and defaults those of ``hicms.physics.links.LinkBudget``."""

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
    """``sgl.*``: the SGL rate model, its fields and defaults those of ``hicms.physics.links.SglChannel``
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
    time: TimeConfig = field(default_factory=TimeConfig)
    geometry: GeometryConfig = field(default_factory=GeometryConfig)
    links: LinkConfig = field(default_factory=LinkConfig)
    sgl: SglConfig = field(default_factory=SglConfig)


def plan_config(cfg: Any) -> PlanConfig:
    """The contact-plan part of a composed configuration, validated."""
    keys = ("scenario", "ground", "time", "geometry", "links", "sgl")
    return build(PlanConfig, {k: to_container(cfg[k]) for k in keys if k in cfg}, "")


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


PRIORITY_ATTRIBUTES = ("delay_tolerance", "arrival_rate", "data_volume")


@dataclass
class PriorityConfig:
    attribute_order: list[str] = field(default_factory=lambda: list(PRIORITY_ATTRIBUTES))
    values: dict[str, dict[str, float]] = field(default_factory=dict)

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
    generation: str = "poisson"  # poisson | exact
    priority: PriorityConfig = field(default_factory=PriorityConfig)

    def validate(self, path: str) -> None:
        require(
            self.generation in ("poisson", "exact"),
            f"{path}.generation",
            self.generation,
            "must be 'poisson' or 'exact'",
        )


@dataclass
class BurstConfig:
    enabled: bool = False
    share: float = 0.0
    rate_per_sat_slot: float | None = None
    rate_on_top: bool = False
    survival_slots: int = 3
    volume_gbit: float = 1.0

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
    name: str = "common"
    burst: BurstConfig = field(default_factory=BurstConfig)


@dataclass
class ResourceConfig:
    ncs_storage_gbit: float = 60.0
    cs_storage_gbit: float = 120.0
    ncs_battery_kj: float = 100.0
    cs_battery_kj: float = 200.0
    sgl_tx_power_w: float = 20.0
    isl_tx_power_w: float = 20.0
    rx_power_w: float = 10.0
    nominal_power_w: float = 5.0
    harvest_power_w: float = 20.0
    depth_of_discharge: float = 0.75
    initial_battery_fraction: float = 1.0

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


@dataclass
class EnvConfig:
    batch_size: int = 1
    action_structure: str = "hierarchical"
    reward_scale_gbit: float = 6.0
    # raise on an out-of-range or masked action (a check per step); false trusts the policy
    check_actions: bool = True
    # the CS's TMS state: "mean" (the paper: mean of the BMS joint state, then the IDL partners) or
    # "own_and_mean" (the CS's own state first, so the TMS sees whether it can downlink itself)
    tms_state: str = "mean"
    # "individual" (the paper: each agent's own Pr - Pe) or "team" (every agent gets the scenario's delivered
    # minus rejected volume per satellite: a shared reward that charges each agent for congestion it causes)
    reward: str = "individual"
    # the relay credit of eq. BMS_pro / TMS_pro (docs/model.md): "store_forward" (the credit of a later
    # downlink by the chosen relay, under the paper's conditions, is paid to the relay decision that earned
    # it), "same_slot" (a relay that downlinks sends on what it accepted in the same slot; the sender is
    # credited under the paper's conditions), "none" (the paper's X~ under one hop per slot) or
    # "unconditional" (an origin is credited with every relayed mission of its that anyone downlinks)
    relay_credit: str = "store_forward"
    # when the TMS may choose an auxiliary domain: "no_station" (only when the CS itself has no station in
    # view) or "always" (whenever its IDL is feasible)
    tms_aux_when: str = "no_station"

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
            self.tms_aux_when in TMS_AUX_WHEN,
            f"{path}.tms_aux_when",
            self.tms_aux_when,
            f"must be one of {TMS_AUX_WHEN}",
        )


@dataclass
class OutageConfig:
    """A two-state (up / down) Markov process per element and slot: up spells last ``mean_up_h`` hours and
    down spells ``mean_down_min`` minutes on average (geometric in slots); ``mean_up_h = 0`` never fails."""

    mean_up_h: float = 0.0
    mean_down_min: float = 30.0

    def validate(self, path: str) -> None:
        require(self.mean_up_h >= 0, f"{path}.mean_up_h", self.mean_up_h, "must be >= 0 (0: never fails)")
        require(self.mean_down_min > 0, f"{path}.mean_down_min", self.mean_down_min, "must be > 0 minutes")


@dataclass
class RainConfig:
    """Rain fade per station: a two-state (clear / rain) Markov process per slot; while it rains the station's
    SGL rates are multiplied by ``rate_factor``; ``mean_clear_h = 0`` never rains."""

    mean_clear_h: float = 0.0
    mean_rain_min: float = 30.0
    rate_factor: float = 0.5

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

    name: str = "none"
    intensity: float = 1.0
    isl: OutageConfig = field(default_factory=OutageConfig)
    idl: OutageConfig = field(default_factory=OutageConfig)
    station: OutageConfig = field(default_factory=OutageConfig)
    safe_mode: OutageConfig = field(default_factory=OutageConfig)
    rain: RainConfig = field(default_factory=RainConfig)

    def validate(self, path: str) -> None:
        require(self.intensity >= 0, f"{path}.intensity", self.intensity, "must be >= 0 (0: no faults)")

    @property
    def active(self) -> bool:
        """Whether any fault can happen: an inactive model leaves every episode exactly fault-free."""
        onsets = [o.mean_up_h for o in (self.isl, self.idl, self.station, self.safe_mode)]
        return self.intensity > 0 and any(h > 0 for h in [*onsets, self.rain.mean_clear_h])


def faults_active(node: Any) -> bool:
    """Whether a composed ``faults`` section (a mapping, or None where the key is absent) can fault."""
    return node is not None and build(FaultConfig, node, "faults").active


@dataclass
class EnvSetup:
    """Everything the environment depends on beyond the contact plan."""

    missions: MissionGenConfig = field(default_factory=MissionGenConfig)
    mode: ModeConfig = field(default_factory=ModeConfig)
    resources: ResourceConfig = field(default_factory=ResourceConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)


def env_setup(cfg: Any) -> EnvSetup:
    """The environment part of a composed configuration, validated."""
    keys = ("missions", "mode", "resources", "env", "faults")
    return build(EnvSetup, {k: to_container(cfg[k]) for k in keys if k in cfg}, "")
