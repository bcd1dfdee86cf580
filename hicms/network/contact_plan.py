"""The contact plan: every satellite's position, sunlight, station visibility and link state at every slot.

This is what the paper obtained from STK. It is computed once per scenario, in torch, and everything downstream
(the environment, CGR, the bound, the exports) reads it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from datetime import datetime

import numpy as np
import torch

from hicms.config import (
    ConfigError,
    ConstellationConfig,
    DomainConfig,
    PlanConfig,
    StationConfig,
    TimeConfig,
    resolve_data_path,
    shipped,
)
from hicms.network.constellation import grid_findings, organise_tles
from hicms.network.topology import KIND_IDL, DomainLayout, Topology, build_topology
from hicms.physics.constants import EARTH_RADIUS_KM
from hicms.physics.ground import elevation_deg, geodetic_to_ecef_km, local_up
from hicms.physics.links import srr_feasible
from hicms.physics.orbits import ELEMENT_NAMES, TleSet, WalkerPattern, propagate_elements, read_tle_file
from hicms.physics.sun import shadow_margin_km, sun_direction, sunlit_seconds
from hicms.physics.time import gmst_rad, iso_utc, julian_date, parse_epoch_utc, rotate_inertial_to_earth_fixed

SAMPLES_PER_CHUNK = 2_000_000  # satellite-samples propagated at once (about 50 MB of float64 positions)

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class FlownDomain:
    """A domain as the plan flies it: its name, mission type and constellation (a TLE file's planes, sizes,
    pattern and phasing filled in). Its mission load is no part of the plan: the env takes the loads from the
    scenario's configuration (``CmsEnv(domains=...)``), so no edit of a plan can change them unseen."""

    name: str
    mission_type: str
    constellation: ConstellationConfig


@dataclass
class ContactPlan:
    """Precomputed scenario tensors (float64 geometry, float32 rates), all on one device."""

    epoch: datetime
    slot_s: float
    n_slots: int
    elevation_mask_deg: float
    los_margin_km: float
    domain_names: list[str]
    domains: list[FlownDomain]
    domain_propagators: list[str]  # per domain: sgp4 (a TLE file) or the Walker propagator
    sat_tle: list[str]  # per satellite: its TLE's three lines (name, line 1, line 2), empty for a Walker one
    stations: list[StationConfig]
    topology: Topology
    sat_elements: torch.Tensor  # [N, 6]
    sat_pos_eci_km: torch.Tensor  # [T, N, 3] at slot starts
    sat_pos_ecef_km: torch.Tensor  # [T, N, 3]
    station_ecef_km: torch.Tensor  # [G, 3]
    elevation_deg: torch.Tensor  # [T, N, G]
    sgl_visible: torch.Tensor  # [T, N, G] bool
    sgl_rate_mbps: torch.Tensor  # [T, N, G], 0 where not visible
    sunlit_s: torch.Tensor  # [T, N]
    link_range_km: torch.Tensor  # [T, E]
    link_feasible: torch.Tensor  # [T, E] bool
    link_rate_mbps: torch.Tensor  # [T, E], 0 where infeasible
    extras: dict = field(default_factory=dict)

    @property
    def n_sats(self) -> int:
        return self.sat_pos_eci_km.shape[1]

    @property
    def n_stations(self) -> int:
        return self.station_ecef_km.shape[0]

    @property
    def n_domains(self) -> int:
        return len(self.domain_names)

    def to(self, device: torch.device | str) -> ContactPlan:
        moved = {k: v.to(device) for k, v in self.__dict__.items() if isinstance(v, torch.Tensor)}
        moved["topology"] = Topology(**{k: v.to(device) for k, v in self.topology.__dict__.items()})
        return replace(self, **moved)


@contextmanager
def _prefixed(prefix: str) -> Iterator[None]:
    """Re-raise a ConfigError with ``prefix`` (the key and value it comes from) in front of its message."""
    try:
        yield
    except ConfigError as err:
        raise ConfigError(f"{prefix}: {err}") from err


def _tle_file_key(path: str, domain: DomainConfig) -> str:
    return f"{path}.constellation.tle_file={domain.constellation.tle_file!r}"


def read_scenario_tles(cfg: PlanConfig) -> dict[str, list[tuple[str, str, str]]]:
    """Every TLE domain's element sets, by domain key, each file checked (hicms.physics.orbits)."""
    out = {}
    for key, domain in cfg.scenario.domains.items():
        if domain.constellation.source == "tle":
            with _prefixed(_tle_file_key(f"scenario.domains.{key}", domain)):
                out[key] = read_tle_file(resolve_data_path(domain.constellation.tle_file))
    return out


def tle_epoch(tles: dict[str, list[tuple[str, str, str]]]) -> datetime:
    """The TLEs' epoch: the latest element set's, floored to the minute (so every TLE but the latest, carried
    back by under a minute, is carried forward)."""
    latest = max(TleSet(t).epochs_jd().max() for t in tles.values())
    return parse_epoch_utc(iso_utc(latest)).replace(second=0, microsecond=0)


def scenario_epoch(cfg: PlanConfig, tles: dict[str, list[tuple[str, str, str]]]) -> datetime:
    """Slot 0: scenario.epoch_utc when it is a date-time, the TLEs' epoch for a scenario that flies TLEs (unless
    it names a date-time), else time.epoch_utc."""
    chosen = cfg.scenario.epoch_utc
    if chosen is not None and chosen != "tle":
        return parse_epoch_utc(chosen)
    if not tles:
        return parse_epoch_utc(cfg.time.epoch_utc)
    if chosen is None and cfg.time.epoch_utc != shipped(TimeConfig, "config.yaml", "time").epoch_utc:
        raise ConfigError(
            f"time.epoch_utc={cfg.time.epoch_utc!r}: a scenario that flies TLEs starts at its TLEs' epoch, "
            "and time.epoch_utc is not used; to fly the TLEs at another time set "
            f"scenario.epoch_utc={cfg.time.epoch_utc!r}"
        )
    epoch = tle_epoch(tles)
    log.info("scenario %s: slot 0 at the TLEs' epoch %s", cfg.scenario.name, epoch.isoformat())
    return epoch


def _domain_propagator(
    domain: DomainConfig,
    path: str,
    epoch: datetime,
    j2: bool,
    device: torch.device,
    tles: list[tuple[str, str, str]] | None,
) -> tuple[Callable[[torch.Tensor], torch.Tensor], np.ndarray, list[str], DomainConfig, list[str]]:
    """A function from times [S] (s after the epoch) to inertial positions [S, N_k, 3], the elements [N_k, 6],
    the satellites' names (the TLE names; empty for a Walker pattern), the domain as flown (a TLE file's planes,
    sizes, pattern and phasing filled in) and the TLE lines flown (empty for a Walker pattern)."""
    con = domain.constellation
    if con.source == "tle":
        where = _tle_file_key(path, domain)
        at_epoch = f"{where} at epoch {epoch.isoformat().replace('+00:00', 'Z')}"
        grid = organise_tles(tles, epoch, at_epoch, con)
        tle_set = TleSet(grid.tles)
        warn_stale_tles(tle_set, epoch, at_epoch, con.stale_days)
        flown = replace(
            domain,
            constellation=replace(
                con,
                planes=grid.planes,
                sats_per_plane=grid.sats_per_plane,
                pattern=grid.pattern,
                phasing=grid.phasing,
            ),
        )

        def tle_positions(times_s: torch.Tensor) -> torch.Tensor:
            with _prefixed(at_epoch):
                return torch.as_tensor(tle_set.positions_teme_km(epoch, times_s.cpu().numpy()), device=device)

        with _prefixed(at_epoch):
            elements = tle_set.mean_elements_at(epoch)
        lines = [f"{name}\n{l1}\n{l2}" for name, l1, l2 in grid.tles]
        return tle_positions, elements, tle_set.names, flown, lines
    pattern = WalkerPattern(
        planes=con.planes,
        sats_per_plane=con.sats_per_plane,
        phasing=con.phasing,
        altitude_km=con.altitude_km,
        inclination_deg=con.inclination_deg,
        raan_spread_deg=con.walker_raan_spread_deg(),
        raan_offset_deg=con.raan_offset_deg,
        eccentricity=con.eccentricity,
        arg_perigee_deg=con.arg_perigee_deg,
    )
    elements = pattern.elements()
    walker = lambda times_s: propagate_elements(elements, times_s, j2=j2, device=device)  # noqa: E731
    flown = replace(domain, constellation=replace(con, pattern=con.pattern or "delta"))
    return walker, elements, [""] * con.n_sats, flown, [""] * con.n_sats


def warn_stale_tles(tle_set: TleSet, epoch, where: str, stale_days: float) -> None:
    """Warn of a TLE flown more than ``stale_days`` from its epoch (sgp4's accuracy degrades by about a km a day
    in LEO); one past ``max_age_days`` was left out when the file was organised."""
    ages = tle_set.age_days(epoch)
    worst = int(np.argmax(ages))
    if ages[worst] > stale_days:
        log.warning(
            "%s: %r is %.0f days from its TLE epoch, past stale_days=%g (sgp4 is accurate for days to weeks; set "
            "scenario.epoch_utc near the TLEs' epochs, or null: the TLEs' own)",
            where,
            tle_set.names[worst],
            ages[worst],
            stale_days,
        )


def check_structure(
    keys: list[str],
    domains: list[DomainConfig],
    layouts: list[DomainLayout],
    propagators: list[Callable[[torch.Tensor], torch.Tensor]],
    topo: Topology,
    feasible: torch.Tensor,
) -> None:
    """Each domain's +Grid against its orbits (hicms.network.constellation.grid_findings): a ConfigError for
    neighbours that are not neighbours in orbit, a warning for a seam that contradicts the pattern or a low
    share of feasible ISLs."""
    times = torch.tensor([0.0, 1.0], dtype=torch.float64, device=feasible.device)
    owner = topo.sat_domain[topo.edges[:, 0]]
    for k, (key, domain, layout, propagate) in enumerate(
        zip(keys, domains, layouts, propagators, strict=True)
    ):
        pos = propagate(times)
        isl = (owner == k) & (topo.edge_kind != KIND_IDL)
        findings = grid_findings(
            domain.name,
            layout.planes,
            layout.sats_per_plane,
            layout.star,
            pos[0],
            pos[1],
            topo.edge_kind[isl],
            feasible[:, isl],
        )
        con = domain.constellation
        source = f"tle_file={con.tle_file!r}" if con.source == "tle" else "Walker pattern"
        for found in findings:
            text = f"scenario.domains.{key} ({domain.name}, {source}): {found.problem}"
            if found.fatal:
                raise ConfigError(text)
            log.warning("%s", text)


def _check_above_margin(elements: np.ndarray, margin_km: float, path: str) -> None:
    perigee_alt = elements[:, 0] * (1.0 - elements[:, 1]) - EARTH_RADIUS_KM
    low = perigee_alt <= margin_km
    if low.any():
        raise ConfigError(
            f"{path}.constellation.altitude_km: perigee altitude {perigee_alt[low].min():.1f} km is not above "
            f"geometry.los_margin_km={margin_km} (the orbit would be inside the atmosphere margin)"
        )


def _require_finite(values: torch.Tensor, what: str, where: Callable[[list[int]], tuple[str, str]]) -> None:
    """Refuse a plan quantity holding a NaN or an infinity: ``where`` turns the first such entry's index into
    its place (slot, satellite, station or link) and the input that place comes from."""
    bad = ~torch.isfinite(values)
    if bool(bad.any()):
        index = [int(i) for i in torch.nonzero(bad)[0]]
        place, cause = where(index)
        raise ConfigError(
            f"contact plan: {what} is {float(values[tuple(index)])} at {place} "
            f"({int(bad.sum())} of {bad.numel()} values are not finite); {cause}"
        )


def build_contact_plan(cfg: PlanConfig, device: torch.device | str = "cpu") -> ContactPlan:
    """Propagate every domain, then derive visibility, sunlight, topology and link states."""
    device = torch.device(device)
    stations = cfg.ground.resolved_stations("ground")  # read first: a bad file fails before any propagation
    tles = read_scenario_tles(cfg)
    epoch = scenario_epoch(cfg, tles)
    slot_s, n_slots, sub = cfg.time.slot_s, cfg.time.n_slots, cfg.geometry.sunlight_substeps
    j2 = cfg.geometry.propagator == "j2"
    # samples every slot_s / sub seconds; every sub-th sample is a slot start
    sample_s = torch.arange(n_slots * sub + 1, dtype=torch.float64, device=device) * (slot_s / sub)

    propagators, elements, layouts, labels, sources, flown_domains, tle_lines = [], [], [], [], [], [], []
    offset = 0
    for key, domain in cfg.scenario.domains.items():
        path = f"scenario.domains.{key}"
        propagate, el, tle_names, domain, lines = _domain_propagator(
            domain, path, epoch, j2, device, tles.get(key)
        )
        con = domain.constellation
        flown_domains.append(domain)
        tle_lines += lines
        domain_labels = [
            f"{path} satellite {j} (plane {j // con.sats_per_plane}, slot {j % con.sats_per_plane}"
            + (f", {name!r})" if name else ")")
            for j, name in enumerate(tle_names)
        ]
        source = f"{path}.constellation" + (f".tle_file={con.tle_file!r}" if con.source == "tle" else "")
        _require_finite(
            torch.as_tensor(el),
            "a mean element",
            lambda i, labels=domain_labels, source=source: (
                f"{ELEMENT_NAMES[i[1]]} of {labels[i[0]]}",
                f"its orbit comes from {source}",
            ),
        )
        _check_above_margin(el, cfg.geometry.los_margin_km, path)
        propagators.append(propagate)
        elements.append(el)
        labels += domain_labels
        sources += [source] * con.n_sats
        layouts.append(
            DomainLayout(con.planes, con.sats_per_plane, con.phasing, con.pattern == "star", offset)
        )
        offset += con.n_sats
    names = [d.name for d in flown_domains]

    def at_sample(sample: int, n: int) -> tuple[str, str]:
        step = f"sub-step {sample % sub} of " if sample % sub else ""
        return f"{step}slot {sample // sub} of {labels[n]}", f"its orbit comes from {sources[n]}"

    # propagate in chunks of slots so that a mega-constellation's sub-slot samples never sit in memory at once:
    # each chunk's shadow margins give its slots' sunlit seconds, its slot starts are kept
    jd = julian_date(epoch) + sample_s / 86400.0
    sun = sun_direction(jd)
    columns = np.cumsum([0] + [len(el) for el in elements])
    sunlit = torch.empty((n_slots, offset), dtype=torch.float64, device=device)
    pos_eci = torch.empty((n_slots, offset, 3), dtype=torch.float64, device=device)
    chunk = max(1, SAMPLES_PER_CHUNK // max(offset, 1)) * sub
    previous = None  # the chunk before's margins from its last whole slot's end on (its slot in progress)
    for first in range(0, n_slots * sub + 1, chunk):
        times = sample_s[first : first + chunk]
        margin = torch.empty((len(times), offset), dtype=torch.float64, device=device)
        for k, propagate in enumerate(propagators):
            pos = propagate(times)
            _require_finite(
                pos,
                "a satellite position in km",
                lambda i, first=first, k=k: at_sample(first + i[0], columns[k] + i[1]),
            )
            margin[:, columns[k] : columns[k + 1]] = shadow_margin_km(pos, sun[first : first + chunk])
            starts = pos[::sub][: max(0, n_slots - first // sub)]
            pos_eci[first // sub : first // sub + len(starts), columns[k] : columns[k + 1]] = starts
        if previous is not None:
            margin = torch.cat((previous, margin))
        slots = (len(margin) - 1) // sub
        if slots:
            windows = margin[: slots * sub + 1].unfold(0, sub + 1, sub).permute(0, 2, 1)  # [slots, sub+1, N]
            done = (first + len(times) - 1) // sub - slots
            sunlit[done : done + slots] = sunlit_seconds(windows, slot_s)
        previous = margin[slots * sub :]
    _require_finite(sunlit, "the sunlit time in s", lambda i: at_sample(i[0] * sub, i[1]))
    pos_ecef = rotate_inertial_to_earth_fixed(pos_eci, gmst_rad(jd[:-1:sub]))

    lat = torch.tensor([s.latitude_deg for s in stations], dtype=torch.float64, device=device)
    lon = torch.tensor([s.longitude_deg for s in stations], dtype=torch.float64, device=device)
    alt = torch.tensor([s.altitude_m for s in stations], dtype=torch.float64, device=device)
    station_ecef = geodetic_to_ecef_km(lat, lon, alt)
    up = local_up(lat, lon)
    # elevation and slant range in chunks of slots, so that their [slots, N, G, 3] sight lines stay small
    elev = torch.empty((n_slots, offset, len(stations)), dtype=torch.float64, device=device)
    slant = torch.empty_like(elev)
    per_chunk = max(1, SAMPLES_PER_CHUNK // max(offset * len(stations), 1))
    for t in range(0, n_slots, per_chunk):
        elev[t : t + per_chunk], slant[t : t + per_chunk] = elevation_deg(
            pos_ecef[t : t + per_chunk], station_ecef, up
        )

    def from_station(i: list[int]) -> tuple[str, str]:
        place, orbit = at_sample(i[0] * sub, i[1])
        station = f"station {stations[i[2]].name!r}"
        return f"{place} seen from {station}", f"{orbit}, and {station} from the ground settings"

    _require_finite(elev, "the elevation in deg", from_station)
    visible = elev >= cfg.geometry.elevation_mask_deg
    sgl = cfg.sgl  # an SglChannel
    sgl_rate = torch.where(visible, sgl.rate_mbps(slant), 0.0).to(torch.float32)
    _require_finite(
        sgl_rate,
        "the SGL rate in Mbps",
        lambda i: (from_station(i)[0], "the rate comes from the sgl settings"),
    )

    topo = build_topology(layouts, names, cfg.scenario.auxiliary_pairs, pos_eci[0].cpu())
    topo = Topology(**{k: v.to(device) for k, v in topo.__dict__.items()})
    r1, r2 = pos_eci[:, topo.edges[:, 0]], pos_eci[:, topo.edges[:, 1]]
    clearance = EARTH_RADIUS_KM + cfg.geometry.los_margin_km
    feasible = srr_feasible(r1, r2, clearance)
    link_range = torch.linalg.vector_norm(r1 - r2, dim=-1)
    budget = cfg.links  # a LinkBudget
    link_rate = torch.where(feasible, budget.rate_mbps(link_range), 0.0).to(torch.float32)

    def on_link(i: list[int]) -> tuple[str, str]:
        a, b = topo.edges[i[1]].tolist()
        return (
            f"slot {i[0]} on link {i[1]} between {labels[a]} and {labels[b]}",
            "the rate comes from the links settings",
        )

    _require_finite(link_rate, "the ISL/IDL rate in Mbps", on_link)
    check_structure(list(cfg.scenario.domains), flown_domains, layouts, propagators, topo, feasible)

    return ContactPlan(
        epoch=epoch,
        slot_s=slot_s,
        n_slots=n_slots,
        elevation_mask_deg=cfg.geometry.elevation_mask_deg,
        los_margin_km=cfg.geometry.los_margin_km,
        domain_names=names,
        domains=[FlownDomain(d.name, d.mission_type, d.constellation) for d in flown_domains],
        domain_propagators=[
            "sgp4" if d.constellation.source == "tle" else cfg.geometry.propagator for d in flown_domains
        ],
        sat_tle=tle_lines,
        stations=stations,
        topology=topo,
        sat_elements=torch.as_tensor(np.concatenate(elements), device=device),
        sat_pos_eci_km=pos_eci,
        sat_pos_ecef_km=pos_ecef,
        station_ecef_km=station_ecef,
        elevation_deg=elev,
        sgl_visible=visible,
        sgl_rate_mbps=sgl_rate,
        sunlit_s=sunlit,
        link_range_km=link_range,
        link_feasible=feasible,
        link_rate_mbps=link_rate,
    )
