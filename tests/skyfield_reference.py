"""The reference our geometry is checked against: sgp4 satellites built from our elements, seen by skyfield.

Shared by the tests and benchmarks/bench_contact_plan.py. Our elements are mean elements whose semi-major axis
is sgp4's Brouwer mean axis (what ``TleSet.mean_elements_at`` reports), so the satellites are initialised
with the Kozai mean motion that sgp4 turns back into exactly that axis. With bstar = 0 the remaining
differences are the terms our J2-secular propagator leaves out (J2 short-period, J3 long-period, and
lunisolar terms for deep-space orbits).
"""

from __future__ import annotations

import math
from datetime import datetime

import numpy as np
from sgp4.api import WGS72, Satrec
from sgp4.earth_gravity import wgs72
from skyfield.api import EarthSatellite, load

from hicms.physics.constants import EARTH_MU_KM3_S2
from hicms.physics.time import julian_date

SGP4_EPOCH_JD = 2433281.5  # sgp4init counts epoch days from 1949 December 31 00:00 UT


def timescale():
    return load.timescale(builtin=True)


def skyfield_times(ts, epoch: datetime, seconds: np.ndarray):
    """skyfield Time array at ``seconds`` after the UTC ``epoch``."""
    return ts.utc(
        epoch.year,
        epoch.month,
        epoch.day,
        epoch.hour,
        epoch.minute,
        epoch.second + epoch.microsecond * 1e-6 + np.asarray(seconds, dtype=np.float64),
    )


def kozai_mean_motion(
    brouwer_rad_min: np.ndarray, inclination_deg: np.ndarray, eccentricity: np.ndarray
) -> np.ndarray:
    """The Kozai mean motion (rad/min) that sgp4init's ``initl`` turns into the given Brouwer mean motion."""
    cos2 = np.cos(np.radians(inclination_deg)) ** 2
    beta2 = 1.0 - eccentricity**2
    d1 = 0.75 * wgs72.j2 * (3.0 * cos2 - 1.0) / (np.sqrt(beta2) * beta2)
    kozai = np.array(brouwer_rad_min, dtype=np.float64)
    for _ in range(30):  # fixed point: the Kozai-Brouwer difference is ~1e-3 relative, so this converges fast
        ak = (wgs72.xke / kozai) ** (2.0 / 3.0)
        delta = d1 / ak**2
        adel = ak * (1.0 - delta**2 - delta * (1.0 / 3.0 + 134.0 * delta**2 / 81.0))
        kozai = brouwer_rad_min * (1.0 + d1 / adel**2)
    return kozai


def satrecs_from_elements(elements: np.ndarray, epoch: datetime) -> list[Satrec]:
    """sgp4 satellites [N] (WGS72, bstar = 0) from our mean elements [N, 6] at ``epoch``."""
    el = np.asarray(elements, dtype=np.float64)
    brouwer = np.sqrt(EARTH_MU_KM3_S2 / el[:, 0] ** 3) * 60.0
    kozai = kozai_mean_motion(brouwer, el[:, 2], el[:, 1])
    epoch_days = julian_date(epoch) - SGP4_EPOCH_JD
    out = []
    for k, (_, ecc, inc, raan, argp, mean_anomaly) in enumerate(el):
        sat = Satrec()
        sat.sgp4init(
            WGS72,
            "i",
            k + 1,
            epoch_days,
            0.0,
            0.0,
            0.0,
            ecc,
            math.radians(argp),
            math.radians(inc),
            math.radians(mean_anomaly),
            kozai[k],
            math.radians(raan),
        )
        out.append(sat)
    return out


def skyfield_satellites(elements: np.ndarray, epoch: datetime, ts) -> list[EarthSatellite]:
    return [EarthSatellite.from_satrec(sat, ts) for sat in satrecs_from_elements(elements, epoch)]
