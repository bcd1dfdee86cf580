"""Orbits: Walker constellations as mean elements, two-body/J2-secular propagation in torch, TLE sets via sgp4.

Inertial vectors are in the frame that GMST rotates into Earth-fixed coordinates (TEME, as sgp4 emits), so
Walker and TLE domains share one pipeline downstream.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np
import torch
from sgp4.api import SGP4_ERRORS, Satrec, SatrecArray

from hicms.config import ConfigError
from hicms.physics.constants import DEG, EARTH_J2, EARTH_MU_KM3_S2, EARTH_RADIUS_KM
from hicms.physics.time import iso_utc, julian_date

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
    raan_spread_deg: float
    raan_offset_deg: float
    eccentricity: float
    arg_perigee_deg: float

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
    # Newton's iterations leave a circular orbit's anomaly at M exactly, so they run on the eccentric orbits only
    ecc = mean_anomaly
    eccentric = torch.nonzero(e != 0).squeeze(1)
    if eccentric.numel():
        ecc = mean_anomaly.clone()
        ecc[:, eccentric] = _eccentric_anomaly(
            mean_anomaly[:, eccentric], e[eccentric].expand(t.shape[0], -1)
        )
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


TLE_COLUMNS = 69
_DECIMAL = r" *\d+\.\d+"
_EXPONENT = r"[ +-][ \d]{4}\d[ +-]\d"  # a mantissa after an assumed decimal point, then the power of ten
_CATALOGUE = r"[ \d]{4}\d|[A-HJ-NP-Z]\d{4}"  # five digits, or Alpha-5 (a letter for the leading digits)
_ANGLE = (lambda v: 0.0 <= v <= 360.0, "[0, 360]")
# each line's fields: first and last column (numbered from 1, as the format is), what it holds, its pattern,
# and for a number the allowed range
_FIELDS = {
    "1": (
        (3, 7, "catalogue number", _CATALOGUE, None),
        (8, 8, "classification", r"[UCS ]", None),
        (19, 20, "epoch year", r"\d\d", None),
        (21, 32, "epoch day of the year", _DECIMAL, (lambda v: 1.0 <= v < 367.0, "[1, 367)")),
        (34, 43, "first derivative of the mean motion", r" *[+-]?\d*\.\d+", None),
        (45, 52, "second derivative of the mean motion", _EXPONENT, None),
        (54, 61, "BSTAR drag term", _EXPONENT, None),
        (63, 63, "ephemeris type", r"[\d ]", None),
        (65, 68, "element set number", r" *\d+", None),
    ),
    "2": (
        (3, 7, "catalogue number", _CATALOGUE, None),
        (9, 16, "inclination in deg", _DECIMAL, (lambda v: 0.0 <= v <= 180.0, "[0, 180]")),
        (18, 25, "right ascension of the ascending node in deg", _DECIMAL, _ANGLE),
        # seven digits after an assumed decimal point, so every well-formed field lies in [0, 1)
        (27, 33, "eccentricity", r"\d{7}", None),
        (35, 42, "argument of perigee in deg", _DECIMAL, _ANGLE),
        (44, 51, "mean anomaly in deg", _DECIMAL, _ANGLE),
        # 17 rev/day is about a circular orbit at the Earth's surface
        (53, 63, "mean motion in rev/day", _DECIMAL, (lambda v: 0.0 < v < 17.0, "(0, 17)")),
        (64, 68, "revolution number", r" *\d+", None),
    ),
}
_FIELD_HINTS = {
    "eccentricity": " (7 digits after an assumed decimal point: 0175002 is 0.0175002, so it lies in [0, 1))",
    "second derivative of the mean motion": " (like ' 12345-6', which is 0.12345e-6)",
    "BSTAR drag term": " (like ' 12345-6', which is 0.12345e-6)",
}
_BLANK_COLUMNS = {"1": (2, 9, 18, 33, 44, 53, 62, 64), "2": (2, 8, 17, 26, 34, 43, 52)}


def tle_checksum(line: str) -> int:
    """The TLE checksum of columns 1-68: the sum of the digits, plus 1 for each minus sign, modulo 10."""
    return sum(int(c) if c.isdigit() else c == "-" for c in line[:68]) % 10


def tle_line_problem(line: str, number: str) -> str | None:
    """What is wrong with TLE line ``number`` ('1' or '2'), or None: line number, length, fields, checksum."""
    if line[:1] != number:
        return f"starts with {line[:1]!r}: line {number} of a TLE starts with {number!r}"
    if len(line) != TLE_COLUMNS:
        cut = " (truncated?)" if len(line) < TLE_COLUMNS else ""
        return f"has {len(line)} columns, a TLE line has {TLE_COLUMNS}{cut}"
    for column in _BLANK_COLUMNS[number]:
        if line[column - 1] != " ":
            return f"column {column} reads {line[column - 1]!r}: it separates two fields and must be blank"
    for first, last, what, pattern, allowed in _FIELDS[number]:
        text = line[first - 1 : last]
        if not re.fullmatch(pattern, text, flags=re.ASCII):
            hint = _FIELD_HINTS.get(what, "")
            return f"columns {first}-{last} ({what}) read {text!r}: not a valid {what}{hint}"
        if allowed is not None and not allowed[0](float(text)):
            return f"columns {first}-{last} ({what}) read {float(text)}: must lie in {allowed[1]}"
    if not line[68].isdigit() or int(line[68]) != tle_checksum(line):
        return (
            f"fails its checksum: column 69 reads {line[68]!r}, but columns 1-68 give {tle_checksum(line)} "
            "(digits plus 1 per minus sign, modulo 10): a corrupted line"
        )
    return None


def _is_element_line(text: str) -> bool:
    """An element line (a line number, then a blank) rather than a name line."""
    return len(text) >= 2 and text[0] in "123456789" and text[1] == " "


def read_tle_file(path: str | Path) -> list[tuple[str, str, str]]:
    """(name, line1, line2) triples from a 3-line (or 2-line) TLE file, every line checked.

    Blank lines and lines starting with ``#`` are skipped; CRLF line ends and trailing blanks are tolerated.
    An element line must start with its line number and have 69 columns, well-formed fields in range and its
    checksum; both lines carry one catalogue number, no satellite appears twice, and sgp4 must accept the set
    at its own epoch. A name line is optional. Errors are ``ConfigError`` naming ``FILE:LINE`` and the fault.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise ConfigError(f"{path}:{line}: not UTF-8 text") from err
    entries = [
        (number, line.rstrip())
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.startswith("#")
    ]
    out: list[tuple[str, str, str]] = []
    first_seen: dict[str, int] = {}
    i = 0
    while i < len(entries):
        name = ""
        if not _is_element_line(entries[i][1]):
            name, i = entries[i][1].strip(), i + 1
        lines = entries[i : i + 2]
        for k, (number, line) in enumerate(lines):
            problem = tle_line_problem(line, str(k + 1))
            if problem is not None:
                raise ConfigError(f"{path}:{number}: TLE line {k + 1} {problem}")
        if len(lines) < 2:
            last = entries[-1][0]
            raise ConfigError(f"{path}:{last}: the file ends before line {len(lines) + 1} of this TLE")
        (n1, l1), (n2, l2) = lines
        catalogue = l1[2:7]
        if l2[2:7] != catalogue:
            raise ConfigError(
                f"{path}:{n2}: TLE line 2 carries catalogue number {l2[2:7]!r}, its line 1 "
                f"(line {n1}) {catalogue!r}"
            )
        if catalogue in first_seen:
            raise ConfigError(
                f"{path}:{n1}: catalogue number {catalogue!r} appears twice "
                f"(first at line {first_seen[catalogue]})"
            )
        first_seen[catalogue] = n1
        sat = Satrec.twoline2rv(l1, l2)
        code = sat.error or sat.sgp4(sat.jdsatepoch, sat.jdsatepochF)[0]
        if code:
            raise ConfigError(f"{path}:{n1}: sgp4 rejects this TLE at its own epoch: {sgp4_error_text(code)}")
        out.append((name or catalogue.strip(), l1, l2))
        i += 2
    if not out:
        raise ConfigError(f"{path}: holds no TLE")
    return out


def sgp4_error_text(code: int) -> str:
    """sgp4's error code with its meaning (sgp4.api.SGP4_ERRORS)."""
    return f"sgp4 error {code}, {SGP4_ERRORS.get(code, 'an error code sgp4 does not document')}"


class TleSet:
    """A set of TLEs propagated with sgp4's vectorized ``SatrecArray`` (positions in TEME)."""

    def __init__(self, tles: list[tuple[str, str, str]]):
        self.names = [name for name, _, _ in tles]
        self.satrecs = [Satrec.twoline2rv(l1, l2) for _, l1, l2 in tles]
        self._array = SatrecArray(self.satrecs)

    def __len__(self) -> int:
        return len(self.satrecs)

    def epochs_jd(self) -> np.ndarray:
        """Each element set's epoch as a Julian date [N]."""
        return np.array([s.jdsatepoch + s.jdsatepochF for s in self.satrecs])

    def age_days(self, epoch: datetime) -> np.ndarray:
        """|epoch - each TLE's epoch| in days: how far sgp4 is asked to carry each TLE."""
        return np.abs(self.epochs_jd() - julian_date(epoch))

    def states_at(self, epoch: datetime) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """sgp4's error code [N], TEME position [N, 3] and velocity [N, 3] of every TLE at ``epoch``."""
        jd0 = julian_date(epoch)
        err, r, v = self._array.sgp4(np.array([math.floor(jd0)]), np.array([jd0 - math.floor(jd0)]))
        return err[:, 0], r[:, 0], v[:, 0]

    def positions_teme_km(self, epoch: datetime, times_s: np.ndarray) -> np.ndarray:
        """Positions [T, N, 3] at ``times_s`` seconds after ``epoch``; a failed propagation is an error."""
        jd0 = julian_date(epoch)
        days = np.asarray(times_s, dtype=np.float64) / 86400.0
        jd_whole = np.full_like(days, math.floor(jd0))
        fraction = (jd0 - math.floor(jd0)) + days
        err, pos, _ = self._array.sgp4(jd_whole, fraction)
        if np.any(err != 0):
            k, t = (int(i) for i in np.argwhere(err != 0)[0])
            raise self._failure(k, int(err[k, t]), jd_whole[t] + fraction[t])
        return np.ascontiguousarray(np.transpose(pos, (1, 0, 2)))

    def mean_elements_at(self, epoch: datetime) -> np.ndarray:
        """sgp4's mean elements [N, 6] (ELEMENT_NAMES) at ``epoch``; a one-off set-up loop, not a hot path."""
        jd0 = julian_date(epoch)
        out = np.empty((len(self), 6), dtype=np.float64)
        for k, sat in enumerate(self.satrecs):
            code = sat.sgp4(math.floor(jd0), jd0 - math.floor(jd0))[0]
            if code:
                raise self._failure(k, code, jd0)
            out[k] = (
                sat.am * sat.radiusearthkm,
                sat.em,
                sat.im / DEG,
                (sat.Om / DEG) % 360.0,
                (sat.om / DEG) % 360.0,
                (sat.mm / DEG) % 360.0,
            )
        return out

    def _failure(self, k: int, code: int, jd: float) -> ConfigError:
        """Satellite k's failed propagation to Julian date ``jd``: whose, and how far from its TLE epoch."""
        sat = self.satrecs[k]
        tle_jd = sat.jdsatepoch + sat.jdsatepochF
        days = jd - tle_jd
        side = "after" if days > 0 else "before"
        return ConfigError(
            f"sgp4 cannot propagate {self.names[k]!r} (catalogue number {sat.satnum_str.strip()}, TLE epoch "
            f"{iso_utc(tle_jd)}) to {iso_utc(jd)}, {abs(days):.1f} days {side} its TLE epoch: "
            f"{sgp4_error_text(code)} (a TLE is accurate for days to weeks around its epoch)"
        )
