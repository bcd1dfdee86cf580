"""Earth stations: WGS84 geodetic sites, their Earth-fixed positions, and elevation angles to satellites."""

from __future__ import annotations

import torch

from hicms.physics.constants import DEG, EARTH_FLATTENING, EARTH_RADIUS_KM


def geodetic_to_ecef_km(lat_deg: torch.Tensor, lon_deg: torch.Tensor, alt_m: torch.Tensor) -> torch.Tensor:
    """WGS84 geodetic coordinates [G] to Earth-fixed positions [G, 3] in km."""
    lat, lon = lat_deg.to(torch.float64) * DEG, lon_deg.to(torch.float64) * DEG
    alt_km = alt_m.to(torch.float64) / 1000.0
    e2 = EARTH_FLATTENING * (2.0 - EARTH_FLATTENING)
    n = EARTH_RADIUS_KM / torch.sqrt(1.0 - e2 * torch.sin(lat) ** 2)
    x = (n + alt_km) * torch.cos(lat) * torch.cos(lon)
    y = (n + alt_km) * torch.cos(lat) * torch.sin(lon)
    z = (n * (1.0 - e2) + alt_km) * torch.sin(lat)
    return torch.stack((x, y, z), dim=-1)


def local_up(lat_deg: torch.Tensor, lon_deg: torch.Tensor) -> torch.Tensor:
    """Unit normals [G, 3] of the WGS84 ellipsoid: the zenith that elevation is measured from."""
    lat, lon = lat_deg.to(torch.float64) * DEG, lon_deg.to(torch.float64) * DEG
    return torch.stack(
        (torch.cos(lat) * torch.cos(lon), torch.cos(lat) * torch.sin(lon), torch.sin(lat)), dim=-1
    )


def elevation_deg(
    sat_ecef_km: torch.Tensor, station_ecef_km: torch.Tensor, station_up: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Elevation [..., N, G] in degrees and slant range [..., N, G] in km of satellites [..., N, 3] from stations."""
    los = sat_ecef_km[..., :, None, :] - station_ecef_km
    slant = torch.linalg.vector_norm(los, dim=-1)
    sin_el = (los * station_up).sum(-1) / slant
    return torch.rad2deg(torch.asin(sin_el.clamp(-1.0, 1.0))), slant
