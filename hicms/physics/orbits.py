"""Orbits: Walker constellations as mean elements, two-body/J2-secular propagation in torch, TLE sets via sgp4.

Inertial vectors are in the frame that GMST rotates into Earth-fixed coordinates (TEME, as sgp4 emits), so
Walker and TLE domains share one pipeline downstream.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np
import torch
from sgp4.api import Satrec, SatrecArray

from hicms.physics.constants import DEG, EARTH_J2, EARTH_MU_KM3_S2, EARTH_RADIUS_KM
from hicms.physics.time import julian_date

ELEMENT_NAMES = (
    "semi_major_axis_km",
    "eccentricity",
    "inclination_deg",
    "raan_deg",
    "arg_perigee_deg",
    "mean_anomaly_deg",
)


@dataclass(frozen=True)
class WalkerPattern:
    """A Walker constellation i:t/p/f; ``raan_spread_deg`` is 360 for a delta and 180 for a star pattern."""

    planes: int
    sats_per_plane: int
    phasing: int
    altitude_km: float
    inclination_deg: float
    raan_spread_deg: float = 360.0
    raan_offset_deg: float = 0.0
    eccentricity: float = 0.0
    arg_perigee_deg: float = 0.0

    @property
    def n_sats(self) -> int:
        return self.planes * self.sats_per_plane

    def elements(self) -> np.ndarray:
        """Mean elements [N, 6] (ELEMENT_NAMES), plane-major: satellite n = plane * sats_per_plane + slot."""
        plane = np.repeat(np.arange(self.planes), self.sats_per_plane)
        slot = np.tile(np.arange(self.sats_per_plane), self.planes)
        raan = self.raan_offset_deg + plane * self.raan_spread_deg / self.planes
        # Walker phasing: a satellite in plane p leads the one in plane p-1 by f * 360 / t degrees.
        mean_anomaly = slot * 360.0 / self.sats_per_plane + plane * self.phasing * 360.0 / self.n_sats
        semi_major = EARTH_RADIUS_KM + self.altitude_km
        out = np.empty((self.n_sats, 6), dtype=np.float64)
        out[:, 0] = semi_major
        out[:, 1] = self.eccentricity
        out[:, 2] = self.inclination_deg
        out[:, 3] = np.mod(raan, 360.0)
        out[:, 4] = self.arg_perigee_deg
        out[:, 5] = np.mod(mean_anomaly, 360.0)
        return out


def secular_rates_rad_s(elements: torch.Tensor, j2: bool) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Rates of (mean anomaly, RAAN, argument of perigee): Kepler, plus first-order J2 secular drift if asked."""
    a, e, inc = elements[:, 0], elements[:, 1], elements[:, 2] * DEG
    n = torch.sqrt(EARTH_MU_KM3_S2 / a**3)
    if not j2:
        zero = torch.zeros_like(n)
        return n, zero, zero
    p = a * (1.0 - e**2)
    k = 1.5 * EARTH_J2 * (EARTH_RADIUS_KM / p) ** 2 * n
    sin2 = torch.sin(inc) ** 2
    raan_dot = -k * torch.cos(inc)
    argp_dot = k * (2.0 - 2.5 * sin2)
    mean_dot = n + k * torch.sqrt(1.0 - e**2) * (1.0 - 1.5 * sin2)
    return mean_dot, raan_dot, argp_dot


def _eccentric_anomaly(mean_anomaly: torch.Tensor, e: torch.Tensor, iterations: int = 12) -> torch.Tensor:
    """Newton's method on Kepler's equation; fixed iterations keep it branch-free and exact for e = 0."""
    ecc = mean_anomaly + e * torch.sin(mean_anomaly)
    for _ in range(iterations):
        ecc = ecc - (ecc - e * torch.sin(ecc) - mean_anomaly) / (1.0 - e * torch.cos(ecc))
    return ecc


def propagate_elements(
    elements: np.ndarray | torch.Tensor,
    times_s: torch.Tensor,
    j2: bool = False,
    device: torch.device | str = "cpu",
) -> torch.Tensor:
    """Inertial positions [T, N, 3] in km at ``times_s`` seconds after the elements' epoch (float64)."""
    el = torch.as_tensor(elements, dtype=torch.float64, device=device)
    t = torch.as_tensor(times_s, dtype=torch.float64, device=device)[:, None]
    mean_dot, raan_dot, argp_dot = secular_rates_rad_s(el, j2)
    a, e, inc = el[:, 0], el[:, 1], el[:, 2] * DEG
    raan = el[:, 3] * DEG + raan_dot * t
    argp = el[:, 4] * DEG + argp_dot * t
    mean_anomaly = torch.remainder(el[:, 5] * DEG + mean_dot * t, 2.0 * math.pi)
    ecc = _eccentric_anomaly(mean_anomaly, e.expand_as(mean_anomaly))
    # perifocal coordinates
    xp = a * (torch.cos(ecc) - e)
    yp = a * torch.sqrt(1.0 - e**2) * torch.sin(ecc)
    cos_o, sin_o = torch.cos(raan), torch.sin(raan)
    cos_w, sin_w = torch.cos(argp), torch.sin(argp)
    cos_i, sin_i = torch.cos(inc), torch.sin(inc)
    x = (cos_o * cos_w - sin_o * sin_w * cos_i) * xp + (-cos_o * sin_w - sin_o * cos_w * cos_i) * yp
    y = (sin_o * cos_w + cos_o * sin_w * cos_i) * xp + (-sin_o * sin_w + cos_o * cos_w * cos_i) * yp
    z = (sin_w * sin_i) * xp + (cos_w * sin_i) * yp
    return torch.stack((x, y, z), dim=-1)


def read_tle_file(path: str | Path) -> list[tuple[str, str, str]]:
    """(name, line1, line2) triples from a 3-line (or 2-line) TLE file; errors name the file and line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"tle_file={str(path)!r} does not exist")
    lines = [ln.rstrip() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    out: list[tuple[str, str, str]] = []
    i = 0
    while i < len(lines):
        name = ""
        if not lines[i].startswith("1 "):
            name, i = lines[i].strip(), i + 1
        if i + 1 >= len(lines) or not lines[i].startswith("1 ") or not lines[i + 1].startswith("2 "):
            raise ValueError(f"tle_file={str(path)!r}: malformed TLE near line {i + 1}")
        out.append((name or lines[i][2:7].strip(), lines[i], lines[i + 1]))
        i += 2
    return out


class TleSet:
    """A set of TLEs propagated with sgp4's vectorized ``SatrecArray`` (positions in TEME)."""

    def __init__(self, tles: list[tuple[str, str, str]]):
        self.names = [name for name, _, _ in tles]
        self.satrecs = [Satrec.twoline2rv(l1, l2) for _, l1, l2 in tles]
        self._array = SatrecArray(self.satrecs)

    def __len__(self) -> int:
        return len(self.satrecs)

    def positions_teme_km(self, epoch: datetime, times_s: np.ndarray) -> np.ndarray:
        """Positions [T, N, 3] at ``times_s`` seconds after ``epoch``; a failed propagation is an error."""
        jd0 = julian_date(epoch)
        days = np.asarray(times_s, dtype=np.float64) / 86400.0
        jd_whole = np.full_like(days, math.floor(jd0))
        fraction = (jd0 - math.floor(jd0)) + days
        err, pos, _ = self._array.sgp4(jd_whole, fraction)
        if np.any(err != 0):
            bad = int(np.argwhere(err != 0)[0, 0])
            raise ValueError(f"sgp4 failed for TLE {self.names[bad]!r} (error code {int(err.max())})")
        return np.ascontiguousarray(np.transpose(pos, (1, 0, 2)))

    def mean_elements_at(self, epoch: datetime) -> np.ndarray:
        """sgp4's mean elements [N, 6] (ELEMENT_NAMES) at ``epoch``; a one-off set-up loop, not a hot path."""
        jd0 = julian_date(epoch)
        out = np.empty((len(self), 6), dtype=np.float64)
        for k, sat in enumerate(self.satrecs):
            sat.sgp4(math.floor(jd0), jd0 - math.floor(jd0))
            out[k] = (
                sat.am * sat.radiusearthkm,
                sat.em,
                sat.im / DEG,
                (sat.Om / DEG) % 360.0,
                (sat.om / DEG) % 360.0,
                (sat.mm / DEG) % 360.0,
            )
        return out
