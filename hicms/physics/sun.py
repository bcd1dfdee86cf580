"""The sun and Earth's shadow: the Astronomical Almanac's low-precision solar position and seconds of sunlight.

The almanac formula is good to about 0.01 deg over 1950-2050, far finer than shadow timing needs
(0.01 deg of solar direction moves a LEO shadow boundary by under 0.2 s).
"""

from __future__ import annotations

import torch

from hicms.physics.constants import DEG, EARTH_RADIUS_KM

_J2000_JD = 2451545.0


def sun_direction(jd_utc: torch.Tensor) -> torch.Tensor:
    """Unit vectors [T, 3] towards the sun in the equatorial frame of date (Astronomical Almanac, sec. C)."""
    n = jd_utc.to(torch.float64) - _J2000_JD
    mean_lon = (280.460 + 0.9856474 * n) * DEG
    anomaly = (357.528 + 0.9856003 * n) * DEG
    ecl_lon = mean_lon + (1.915 * torch.sin(anomaly) + 0.020 * torch.sin(2.0 * anomaly)) * DEG
    obliquity = (23.439 - 4.0e-7 * n) * DEG
    return torch.stack(
        (
            torch.cos(ecl_lon),
            torch.cos(obliquity) * torch.sin(ecl_lon),
            torch.sin(obliquity) * torch.sin(ecl_lon),
        ),
        dim=-1,
    )


def shadow_margin_km(pos_eci_km: torch.Tensor, sun_dir: torch.Tensor) -> torch.Tensor:
    """Signed distance [..., N] from Earth's cylindrical shadow: > 0 sunlit, < 0 in shadow.

    Behind the Earth (r . s < 0) it is the distance from the shadow axis minus the Earth radius; on the day side
    it is the radius minus the Earth radius, which meets the other branch continuously at r . s = 0, so a
    sign change between two samples brackets one boundary crossing.
    """
    along = (pos_eci_km * sun_dir[..., None, :]).sum(-1)
    radius = torch.linalg.vector_norm(pos_eci_km, dim=-1)
    off_axis = torch.sqrt((radius**2 - along**2).clamp_min(0.0))
    return torch.where(along < 0.0, off_axis, radius) - EARTH_RADIUS_KM


def sunlit_seconds(margin_km: torch.Tensor, slot_s: float) -> torch.Tensor:
    """Seconds of sunlight per slot [T, N] from shadow margins sampled [T, S+1, N] at S equal sub-steps.

    Within a sub-step whose ends differ in sign the crossing time is interpolated linearly.
    """
    start, end = margin_km[:, :-1], margin_km[:, 1:]
    step_s = slot_s / (margin_km.shape[1] - 1)
    both_lit = (start > 0) & (end > 0)
    crossing = (start > 0) != (end > 0)
    frac_to_cross = start / (start - end).where(crossing, torch.ones_like(start))
    lit_fraction = torch.where(start > 0, frac_to_cross, 1.0 - frac_to_cross)
    seconds = torch.where(both_lit, step_s, torch.where(crossing, lit_fraction * step_s, 0.0))
    return seconds.sum(1)
