"""Time scales and Earth rotation: UTC epochs to Julian dates, and GMST as sgp4 uses it (IAU 1982)."""

from __future__ import annotations

import math
from datetime import UTC, datetime

import torch

_J2000_JD = 2451545.0
_UNIX_EPOCH_JD = 2440587.5  # 1970-01-01T00:00:00Z


def parse_epoch_utc(text: str) -> datetime:
    """ISO 8601 text (``2022-10-15T04:00:00Z``) to an aware UTC datetime; a clear error otherwise."""
    try:
        moment = datetime.fromisoformat(text.replace("Z", "+00:00"))
    except ValueError as err:
        raise ValueError(
            f"epoch_utc={text!r} is not an ISO 8601 date-time (e.g. 2022-10-15T04:00:00Z)"
        ) from err
    if moment.tzinfo is None:
        moment = moment.replace(tzinfo=UTC)
    return moment.astimezone(UTC)


def julian_date(moment: datetime) -> float:
    """Julian date (UTC taken as UT1: the 0.1 s difference is far below a 100 s slot)."""
    unix_s = moment.timestamp()
    return unix_s / 86400.0 + _UNIX_EPOCH_JD


def iso_utc(jd: float) -> str:
    """A Julian date (UTC) as ISO 8601 text to the second, ``2022-10-15T04:00:00Z``."""
    moment = datetime.fromtimestamp(round((jd - _UNIX_EPOCH_JD) * 86400.0), UTC)
    return moment.isoformat().replace("+00:00", "Z")


def gmst_rad(jd_ut1: torch.Tensor) -> torch.Tensor:
    """Greenwich mean sidereal angle, IAU 1982 (Vallado's ``gstime``, the rotation sgp4's TEME frame expects)."""
    jd_ut1 = jd_ut1.to(torch.float64)
    tut1 = (jd_ut1 - _J2000_JD) / 36525.0
    seconds = (
        -6.2e-6 * tut1**3 + 0.093104 * tut1**2 + (876600.0 * 3600.0 + 8640184.812866) * tut1 + 67310.54841
    )
    return torch.remainder(seconds * (2.0 * math.pi / 86400.0), 2.0 * math.pi)


def rotate_inertial_to_earth_fixed(pos_eci_km: torch.Tensor, gmst: torch.Tensor) -> torch.Tensor:
    """Rotate [T, N, 3] inertial (TEME-like) vectors into the Earth-fixed frame by the GMST angle [T]."""
    cos_g = torch.cos(gmst)[:, None]
    sin_g = torch.sin(gmst)[:, None]
    x, y, z = pos_eci_km.unbind(-1)
    return torch.stack((cos_g * x + sin_g * y, -sin_g * x + cos_g * y, z), dim=-1)
