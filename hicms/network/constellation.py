"""A domain's +Grid from the satellites as they fly: a TLE file organised into planes, and the structure checks
every domain (Walker or TLE) passes when its plan is built.

A CelesTrak file lists satellites in catalogue order, with in-orbit spares, satellites being raised or lowered
and decayed ones among them. The +Grid of the paper needs planes of equal size, each in orbital order, planes in
RAAN order. The rules (docs/own_constellation.md):

1. a satellite sgp4 cannot carry to the scenario epoch is left out (decayed, or its TLE too old);
2. the shell: the densest band of ``shell_tolerance_km`` either side in mean altitude, within
   ``shell_tolerance_deg`` of that band's median inclination; the others (spares in parking orbits, satellites being raised, lowered or
   de-orbited) are left out;
3. planes: RAANs sorted round the circle are cut at the ``planes`` largest gaps; with no count given, at the
   count whose smallest cut gap most exceeds the next gap (the planes stand out from the spread within them);
4. ``star`` when the widest gap between neighbouring planes exceeds ``STAR_GAP_RATIO`` times the median of the
   others (planes over about 180 deg, a counter-rotating seam), else ``delta``; plane 0 follows the widest gap;
5. satellites per plane: the count given, or the smallest plane's; a larger plane keeps that many by dropping,
   while it has too many, one of its two satellites closest in argument of latitude (the one whose other
   neighbour is nearer): the kept satellites are as evenly spread as the plane allows;
6. within a plane satellites run in increasing argument of latitude u at the epoch; each plane's first satellite
   is the one that leads plane p-1's first by the smallest angle above -1/4 of the in-plane spacing, so that
   slot s of neighbouring planes are the satellites that meet; a delta's seam phasing F pairs the last plane's
   slot s with the first plane's slot s + F by the same rule.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from datetime import datetime

import numpy as np
import torch

from hicms.config import ConfigError, ConstellationConfig
from hicms.physics.constants import EARTH_RADIUS_KM
from hicms.physics.orbits import TleSet, sgp4_error_text
from hicms.physics.time import julian_date

log = logging.getLogger(__name__)

EQUATORIAL_DEG = 1.0  # below this inclination (or above 180 minus it) an orbit's RAAN is not defined
SMALL_PLANE_SHARE = 0.5  # a detected RAAN cluster below this share of the median plane is left out
MAX_SINGLE_PLANE_SPREAD_DEG = 10.0  # one plane's RAANs within this (the planes' spread when there is one)
STAR_GAP_RATIO = 1.5  # the widest plane gap over the median of the others above which a pattern is a star
MIN_PLANE_GAP_DEG = 2.0  # RAAN gaps below this never separate planes (the spread within a plane)
LEAD_WINDOW = (
    0.25  # of the in-plane spacing: how far behind a satellite of the next plane may be and still pair
)
# a domain's ISLs feasible over the cycle below this share are warned of (a +Grid of adjacent satellites keeps
# nearly all of them: 100 % intra-plane for every shipped Walker domain)
MIN_FEASIBLE_ISL_SHARE = 0.9


@dataclass(frozen=True)
class LeftOut:
    name: str
    catalogue: str
    why: str


@dataclass(frozen=True)
class TleGrid:
    """A TLE file organised as a +Grid: ``tles`` plane-major in orbital order, and what was left out."""

    tles: list[tuple[str, str, str]]
    planes: int
    sats_per_plane: int
    star: bool
    phasing: int
    plane_raan_deg: list[float]
    left_out: list[LeftOut]

    @property
    def pattern(self) -> str:
        return "star" if self.star else "delta"


def _wrap360(deg: np.ndarray) -> np.ndarray:
    return np.mod(deg, 360.0)


def orbit_angles(r: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inclination, RAAN and argument of latitude (deg) [N] of positions and velocities [N, 3] (the osculating
    plane: exact for where the satellite is, which is what ordering needs)."""
    h = np.cross(r, v)
    h = h / np.linalg.norm(h, axis=1, keepdims=True)
    inc = np.degrees(np.arccos(np.clip(h[:, 2], -1.0, 1.0)))
    raan = np.arctan2(h[:, 0], -h[:, 1])
    # a near-equatorial orbit has no node to speak of: its RAAN reads 0 and u counts from the x axis
    raan = np.where(np.minimum(inc, 180.0 - inc) < EQUATORIAL_DEG, 0.0, raan)
    node = np.stack((np.cos(raan), np.sin(raan), np.zeros_like(raan)), axis=1)
    in_plane = np.cross(h, node)
    u = np.arctan2(np.einsum("ij,ij->i", r, in_plane), np.einsum("ij,ij->i", r, node))
    return inc, _wrap360(np.degrees(raan)), _wrap360(np.degrees(u))


def plane_cuts(raan_deg: np.ndarray, planes: int | None) -> tuple[np.ndarray, int]:
    """Each satellite's RAAN cluster (0 = the cluster after the widest gap, counting up in RAAN), and the count."""
    order = np.argsort(raan_deg, kind="stable")
    sorted_raan = raan_deg[order]
    gaps = _wrap360(np.roll(sorted_raan, -1) - sorted_raan)  # gap after each sorted satellite
    if len(raan_deg) == 1:
        gaps = np.array([360.0])
    widest_first = np.argsort(-gaps, kind="stable")
    if planes is None:
        ranked = gaps[widest_first]
        candidates = [p for p in range(1, len(ranked) + 1) if ranked[p - 1] >= MIN_PLANE_GAP_DEG]
        if not candidates:
            candidates = [1]
        after = lambda p: max(ranked[p], 0.1) if p < len(ranked) else 0.1  # noqa: E731
        planes = max(candidates, key=lambda p: (ranked[p - 1] / after(p), -p))
    cut_after = np.sort(widest_first[:planes])  # sorted positions after which a new plane starts
    # a sorted satellite's cluster: the cuts before it; the run wrapping past 360 deg joins the first cluster
    label_sorted = np.searchsorted(cut_after, np.arange(len(raan_deg)), side="left") % planes
    labels = np.empty_like(label_sorted)
    labels[order] = label_sorted
    return labels, planes


def circular_mean_deg(deg: np.ndarray) -> float:
    rad = np.radians(deg)
    return float(np.degrees(np.arctan2(np.sin(rad).mean(), np.cos(rad).mean())) % 360.0)


def thin_plane(u_deg: np.ndarray, keep: int) -> np.ndarray:
    """Indices into ``u_deg`` of ``keep`` satellites spread as evenly as the plane allows (rule 5)."""
    kept = list(np.argsort(u_deg, kind="stable"))
    while len(kept) > keep:
        u = u_deg[kept]
        gap_after = _wrap360(np.roll(u, -1) - u)  # gap from kept[i] to kept[i+1]
        i = int(np.argmin(gap_after))
        j = (i + 1) % len(kept)
        # drop, of the closest pair (i, j), the one whose other neighbour is nearer
        before_i = gap_after[i - 1]
        after_j = gap_after[j]
        kept.pop(i if before_i <= after_j else j)
    return np.array(kept, dtype=np.int64)


def best_rotation(u_from: np.ndarray, u_to: np.ndarray) -> int:
    """The shift r for which ``u_to[(s + r) % S]`` leads ``u_from[s]`` by the least angle above -1/4 spacing."""
    s_count = len(u_from)
    window = LEAD_WINDOW * 360.0 / s_count
    costs = [float(_wrap360(np.roll(u_to, -r) - u_from + window).sum()) for r in range(s_count)]
    return int(np.argmin(costs))


def _left_out_note(left: list[LeftOut]) -> str:
    return f"; {len(left)} satellites were left out, first {left[0].name!r}: {left[0].why}" if left else ""


def densest_band(values: np.ndarray, tolerance: float) -> float:
    """The value whose band of +- ``tolerance`` holds the most values (the lowest such, on a tie)."""
    ordered = np.sort(values)
    counts = np.searchsorted(ordered, ordered + tolerance, side="right") - np.searchsorted(
        ordered, ordered - tolerance, side="left"
    )
    return float(ordered[int(np.argmax(counts))])


def organise_tles(
    tles: list[tuple[str, str, str]],
    epoch: datetime,
    where: str,
    con: ConstellationConfig,
    list_left_out: bool = False,
) -> TleGrid:
    """The +Grid of a TLE file at ``epoch`` (the module's rules), under a TLE domain's settings ``con`` (its
    plane count, satellites per plane, pattern, shell tolerances and age limit);
    ``where`` names the file in messages. The log says how many satellites were left out and why; each of
    them is listed at INFO with ``list_left_out`` (``python -m hicms.tle``), else at DEBUG."""
    planes, sats_per_plane, pattern = con.planes, con.sats_per_plane, con.pattern
    shell_tolerance_km, shell_tolerance_deg, max_age_days = (
        con.shell_tolerance_km,
        con.shell_tolerance_deg,
        con.max_age_days,
    )
    tle_set = TleSet(tles)
    err, r, v = tle_set.states_at(epoch)
    ages = tle_set.age_days(epoch)
    left: list[LeftOut] = []
    names = [name for name, _, _ in tles]
    catalogue = [l1[2:7].strip() for _, l1, _ in tles]
    too_old = ages > max_age_days
    for k in np.flatnonzero(too_old):
        left.append(
            LeftOut(
                names[k], catalogue[k], f"its TLE is {ages[k]:.0f} days from the epoch, past max_age_days"
            )
        )
    for k in np.flatnonzero((err != 0) & ~too_old):
        left.append(
            LeftOut(
                names[k], catalogue[k], f"sgp4 cannot carry it to the epoch: {sgp4_error_text(int(err[k]))}"
            )
        )
    ok = np.flatnonzero((err == 0) & ~too_old)
    if ok.size == 0:
        k = int(np.argmin(ages))
        if too_old.all():
            raise ConfigError(
                f"{where}: {names[k]!r}, the satellite closest to the epoch, is {ages[k]:.0f} days from its TLE "
                f"epoch: more than max_age_days={max_age_days:g}; set scenario.epoch_utc near the TLEs' epochs "
                "(or null: the TLEs' own)"
            )
        first = int(np.flatnonzero(err != 0)[0])
        raise ConfigError(
            f"{where}: sgp4 carries none of its {len(tles)} satellites to the epoch, {names[first]!r} "
            f"(catalogue number {catalogue[first]}, {ages[first]:.0f} days from its TLE epoch) with "
            f"{sgp4_error_text(int(err[first]))}"
        )
    # sgp4's mean elements at the epoch (set by each satellite's own call): altitude and inclination without
    # the short-period terms; a set-up loop over the satellites, not a hot path
    jd = julian_date(epoch)
    altitude, mean_inc = np.empty(ok.size), np.empty(ok.size)
    for i, k in enumerate(ok):
        sat = tle_set.satrecs[k]
        sat.sgp4(math.floor(jd), jd - math.floor(jd))
        altitude[i], mean_inc[i] = sat.am * sat.radiusearthkm - EARTH_RADIUS_KM, math.degrees(sat.im)
    # the shell: the densest band of mean altitude, then its median inclination
    alt0 = densest_band(altitude, shell_tolerance_km)
    near = np.abs(altitude - alt0) <= shell_tolerance_km
    inc0 = float(np.median(mean_inc[near]))
    in_shell = near & (np.abs(mean_inc - inc0) <= shell_tolerance_deg)
    for k, alt, inc in zip(ok[~in_shell], altitude[~in_shell], mean_inc[~in_shell], strict=True):
        left.append(
            LeftOut(
                names[k],
                catalogue[k],
                f"off the shell: mean altitude {alt:.1f} km, inclination {inc:.2f} deg (shell: {alt0:.1f} km "
                f"+- {shell_tolerance_km:g}, {inc0:.2f} deg +- {shell_tolerance_deg:g})",
            )
        )
    shell = ok[in_shell]
    _, raan, u = orbit_angles(r[shell], v[shell])
    if planes is not None and planes > len(shell):
        raise ConfigError(
            f"{where}: planes={planes}, but only {len(shell)} satellites are on the shell"
            + _left_out_note(left)
        )
    equatorial = min(inc0, 180.0 - inc0) < EQUATORIAL_DEG
    if equatorial:
        # no RAAN to tell planes by: the shell is one plane
        if planes not in (None, 1):
            raise ConfigError(
                f"{where}: planes={planes}, but the shell is near-equatorial (inclination {inc0:.2f} deg): its "
                "orbits have no RAAN to tell planes by, so it is one plane"
            )
        labels, n_planes = np.zeros(len(shell), dtype=np.int64), 1
    else:
        labels, n_planes = plane_cuts(raan, planes)
    counts = np.bincount(labels, minlength=n_planes)
    if planes is None and n_planes > 1:
        # a RAAN cluster far smaller than a plane: a satellite changing plane, or a plane still being filled
        small = counts < SMALL_PLANE_SHARE * float(np.median(counts))
        for p in np.flatnonzero(small):
            members = np.flatnonzero(labels == p)
            for k in members:
                i = shell[k]
                left.append(
                    LeftOut(
                        names[i],
                        catalogue[i],
                        f"between planes: its RAAN cluster at {circular_mean_deg(raan[members]):.1f} deg holds "
                        f"{len(members)} satellites against a median plane of {np.median(counts):.0f} (a "
                        "satellite changing plane, or a plane being filled)",
                    )
                )
        if small.any():
            keep = ~small[labels]
            shell, raan, u = shell[keep], raan[keep], u[keep]
            labels = np.cumsum(~small)[labels[keep]] - 1
            n_planes = int((~small).sum())
            counts = np.bincount(labels, minlength=n_planes)
    plane_raan = np.array([circular_mean_deg(raan[labels == p]) for p in range(n_planes)])
    # plane order: counting up in RAAN from the plane after the widest gap between planes
    by_raan = np.argsort(plane_raan, kind="stable")
    plane_gaps = (
        _wrap360(np.roll(plane_raan[by_raan], -1) - plane_raan[by_raan]) if n_planes > 1 else np.zeros(1)
    )
    widest = int(np.argmax(plane_gaps))
    plane_order = np.roll(by_raan, -(widest + 1))
    spread = np.array(
        [np.abs((raan[labels == p] - plane_raan[p] + 180.0) % 360.0 - 180.0).max() for p in range(n_planes)]
    )
    if not equatorial and n_planes == 1 and spread.max() > MAX_SINGLE_PLANE_SPREAD_DEG:
        _, natural = plane_cuts(raan, None)
        raise ConfigError(
            f"{where}: planes=1 puts satellites up to {spread.max():.1f} deg of RAAN apart into one plane, more "
            f"than {MAX_SINGLE_PLANE_SPREAD_DEG:g}: not one orbital plane (the RAANs form {natural} planes)"
        )
    if n_planes > 1:
        if spread.max() > plane_gaps.min() / 2:
            p = int(np.argmax(spread))
            _, natural = plane_cuts(raan, None)
            raise ConfigError(
                f"{where}: planes={n_planes} puts satellites up to {spread[p]:.1f} deg of RAAN apart into the plane "
                f"at {plane_raan[p]:.1f} deg, more than half the {plane_gaps.min():.1f} deg between the closest "
                f"planes: not one orbital plane (the RAANs form {natural} planes)"
            )
    if n_planes >= 2:
        others = np.delete(plane_gaps, widest)
        star = bool(plane_gaps[widest] > STAR_GAP_RATIO * float(np.median(others)))
    else:
        star = False
    if pattern is not None and (pattern == "star") != star:
        log.warning(
            "%s: pattern=%s is set, but the planes' RAANs (%s deg) look like a %s",
            where,
            pattern,
            ", ".join(f"{plane_raan[p]:.1f}" for p in plane_order),
            "star" if star else "delta",
        )
        star = pattern == "star"
    s_count = int(counts.min()) if sats_per_plane is None else sats_per_plane
    short = [p for p in range(n_planes) if counts[p] < s_count]
    if short:
        p = short[0]
        raise ConfigError(
            f"{where}: the plane at RAAN {plane_raan[p]:.1f} deg holds {counts[p]} satellites on the shell, "
            f"fewer than sats_per_plane={s_count} (plane sizes: {sorted(counts.tolist())}); the +Grid needs "
            "equal planes: set sats_per_plane to at most the smallest"
            + (
                f"; {len(left)} satellites were left out, first {left[0].name!r}: {left[0].why}"
                if left
                else ""
            )
        )
    ordered: list[np.ndarray] = []  # per plane, indices into ``shell`` in slot order
    for p in plane_order:
        members = np.flatnonzero(labels == p)
        kept = members[thin_plane(u[members], s_count)]
        for k in sorted(set(members.tolist()) - set(kept.tolist())):
            i = shell[k]
            left.append(
                LeftOut(
                    names[i],
                    catalogue[i],
                    f"a spare: its plane (RAAN {plane_raan[p]:.1f} deg) holds {len(members)} satellites, "
                    f"the +Grid {s_count}",
                )
            )
        kept = kept[np.argsort(u[kept], kind="stable")]
        if not ordered:
            start = 0
        else:
            start = best_rotation(u[ordered[-1]], u[kept])
        ordered.append(np.roll(kept, -start))
    phasing = 0
    if not star and n_planes >= 3:
        phasing = best_rotation(u[ordered[-1]], u[ordered[0]])
    left.sort(key=lambda out: (out.catalogue, out.name))
    flat = np.concatenate(ordered)
    kept_tles = [tles[shell[k]] for k in flat]
    grid = TleGrid(
        tles=kept_tles,
        planes=n_planes,
        sats_per_plane=s_count,
        star=star,
        phasing=phasing,
        plane_raan_deg=[float(plane_raan[p]) for p in plane_order],
        left_out=left,
    )
    reasons = {
        "its TLE is": ("too old",) * 2,
        "sgp4 cannot": ("not carried by sgp4",) * 2,
        "off the shell": ("off the shell",) * 2,
        "between planes": ("between planes",) * 2,
        "a spare": ("spare", "spares"),
    }
    counts_by = {}
    for key, (one, many) in reasons.items():
        n = sum(o.why.startswith(key) for o in left)
        counts_by[one if n == 1 else many] = n
    log.info(
        "%s: %d of %d satellites in %d planes x %d (%s%s), planes at RAAN %s deg; left out: %s",
        where,
        len(kept_tles),
        len(tles),
        n_planes,
        s_count,
        grid.pattern,
        f", seam phasing {phasing}" if not star and n_planes >= 3 else "",
        ", ".join(f"{x:.1f}" for x in grid.plane_raan_deg),
        ", ".join(f"{n} {label}" for label, n in counts_by.items() if n) or "none",
    )
    level = logging.INFO if list_left_out else logging.DEBUG
    for out in left:
        log.log(level, "%s: left out %r (catalogue number %s): %s", where, out.name, out.catalogue, out.why)
    return grid


# --------------------------------------------------------------------------------------- structure checks
@dataclass(frozen=True)
class StructureFinding:
    domain: str
    problem: str
    fatal: bool


def grid_findings(
    name: str,
    planes: int,
    sats_per_plane: int,
    star: bool,
    pos0: torch.Tensor,
    pos1: torch.Tensor,
    isl_kind: torch.Tensor,
    isl_feasible: torch.Tensor,
) -> list[StructureFinding]:
    """What is wrong with one domain's +Grid: slot order that is not orbital order within a plane (fatal),
    plane order that is not RAAN order (fatal), a seam that contradicts the pattern, or a low share of feasible
    ISLs over the cycle. ``pos0``/``pos1`` are its satellites' inertial positions [N, 3] at two close times,
    ``isl_kind`` [E] and ``isl_feasible`` [T, E] its ISLs' kinds and states."""
    found: list[StructureFinding] = []

    def note(problem: str, fatal: bool) -> None:
        found.append(StructureFinding(name, problem, fatal))

    r0, r1 = pos0.double().cpu().numpy(), pos1.double().cpu().numpy()
    inc, raan, u = orbit_angles(r0, r1 - r0)
    u = u.reshape(planes, sats_per_plane)
    # near-equatorial orbits have no RAAN: planes cannot be told apart, only each plane's order checked
    has_raan = float(np.median(np.minimum(inc, 180.0 - inc))) >= EQUATORIAL_DEG
    if has_raan:
        by_plane = raan.reshape(planes, sats_per_plane)
        centre = np.array([circular_mean_deg(by_plane[p]) for p in range(planes)])
        spread = np.abs((by_plane - centre[:, None] + 180.0) % 360.0 - 180.0).max(axis=1)
        between = (np.diff(np.sort(centre), append=np.sort(centre)[0] + 360.0)).min() if planes > 1 else 360.0
        limit = min(MAX_SINGLE_PLANE_SPREAD_DEG, between / 2) if planes > 1 else MAX_SINGLE_PLANE_SPREAD_DEG
        wide = np.flatnonzero(spread > limit)
        if wide.size:
            p = int(wide[0])
            note(
                f"plane {p}'s satellites spread over {spread[p]:.1f} deg of RAAN (more than {limit:.1f}): "
                "not one orbital plane",
                True,
            )
    if sats_per_plane >= 3:
        winding = _wrap360(np.roll(u, -1, axis=1) - u).sum(axis=1) / 360.0
        bad = np.flatnonzero(np.abs(winding - 1.0) > 1e-6)
        if bad.size:
            p = int(bad[0])
            note(
                f"plane {p}'s satellites are not in orbital order: going from slot to slot goes "
                f"{winding[p]:.0f} times round the orbit (intra-plane ISLs join satellites that are not "
                "neighbours)",
                True,
            )
    if planes >= 3 and has_raan:
        plane_raan = centre
        steps = (np.diff(plane_raan) + 180.0) % 360.0 - 180.0
        if not (np.all(steps > 0) or np.all(steps < 0)) or np.abs(steps).sum() >= 360.0:
            note(
                "planes are not in RAAN order (plane RAANs "
                + ", ".join(f"{x:.1f}" for x in plane_raan)
                + " deg): inter-plane ISLs join planes that are not neighbours",
                True,
            )
        else:
            seam = 360.0 - float(np.abs(steps).sum())
            typical = float(np.median(np.abs(steps)))
            looks_star = seam > STAR_GAP_RATIO * typical
            if looks_star != star:
                built = "no ISLs across it" if star else "ISLs across it"
                note(
                    f"pattern is {'star' if star else 'delta'}, but the seam between the last and the first "
                    f"plane spans {seam:.1f} deg against {typical:.1f} deg between the others (a "
                    f"{'star' if looks_star else 'delta'}); the +Grid has {built}",
                    False,
                )
    if isl_feasible.numel():
        share = float(isl_feasible.double().mean())
        if share < MIN_FEASIBLE_ISL_SHARE:
            kinds = ", ".join(
                f"{what} {float(isl_feasible[:, isl_kind == k].double().mean()):.0%}"
                for k, what in ((0, "intra-plane"), (1, "inter-plane"))
                if bool((isl_kind == k).any())
            )
            note(
                f"only {share:.0%} of its ISL-slots are feasible ({kinds}; below "
                f"{MIN_FEASIBLE_ISL_SHARE:.0%}): neighbours in the +Grid are often out of each other's sight",
                False,
            )
    return found
