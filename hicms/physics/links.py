"""Links: SRR feasibility (geocentric angle against theta_max), slant ranges and link-budget rates."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from hicms.physics.constants import BOLTZMANN_J_K, SPEED_OF_LIGHT_KM_S


def slot_volume_gbit(rate_mbps, slot_s: float):
    """Gbit a link at ``rate_mbps`` moves in one slot (eq. Link's capacity); a torch tensor or a numpy array,
    so that the env's step and the LP bound read the same capacity."""
    return rate_mbps * slot_s / 1e3


def geocentric_angle_rad(r1: torch.Tensor, r2: torch.Tensor) -> torch.Tensor:
    """Angle at the Earth's centre between position vectors [..., 3] (atan2 form: exact at small angles)."""
    cross = torch.linalg.vector_norm(torch.linalg.cross(r1, r2), dim=-1)
    return torch.atan2(cross, (r1 * r2).sum(-1))


def theta_max_rad(
    radius1_km: torch.Tensor, radius2_km: torch.Tensor, clearance_radius_km: float
) -> torch.Tensor:
    """SRR's largest geocentric angle with line of sight: arccos(R/r1) + arccos(R/r2), R = Earth + margin."""
    return torch.acos((clearance_radius_km / radius1_km).clamp(max=1.0)) + torch.acos(
        (clearance_radius_km / radius2_km).clamp(max=1.0)
    )


def srr_feasible(r1: torch.Tensor, r2: torch.Tensor, clearance_radius_km: float) -> torch.Tensor:
    """l^t = 1 where the geocentric angle is within theta_max (the line of sight clears the margin sphere)."""
    n1 = torch.linalg.vector_norm(r1, dim=-1)
    n2 = torch.linalg.vector_norm(r2, dim=-1)
    return geocentric_angle_rad(r1, r2) <= theta_max_rad(n1, n2, clearance_radius_km)


@dataclass(frozen=True)
class LinkBudget:
    """ISL/IDL budget of the paper's Cs^t: rate = P G_t G_r / (k T_n (Eb/N0) L M), L the free-space loss.

    The shipped values (conf/config.yaml, ``links``) describe a Ka-band ISL terminal (26 GHz, 0.3 m dishes of
    35 dBi, 500 K, BPSK at BER 1e-5 with Eb/N0 = 9.6 dB, 3 dB margin); with the paper's P_sst = 20 W the rate
    is 160 Mbps at ~2,900 km and 80 Mbps at ~4,100 km, and the paper's range [80, 160] Mbps clips the rest.
    """

    tx_power_w: float
    frequency_hz: float
    tx_gain_dbi: float
    rx_gain_dbi: float
    noise_temperature_k: float
    ebn0_required_db: float
    margin_db: float
    min_rate_mbps: float
    max_rate_mbps: float

    def rate_mbps(self, slant_range_km: torch.Tensor) -> torch.Tensor:
        """Achievable rate at a slant range, clipped to [min_rate_mbps, max_rate_mbps]."""
        loss = (4.0 * math.pi * slant_range_km * self.frequency_hz / SPEED_OF_LIGHT_KM_S) ** 2
        gains = 10.0 ** (
            (self.tx_gain_dbi + self.rx_gain_dbi - self.ebn0_required_db - self.margin_db) / 10.0
        )
        rate_bps = self.tx_power_w * gains / (BOLTZMANN_J_K * self.noise_temperature_k * loss)
        return (rate_bps / 1.0e6).clamp(self.min_rate_mbps, self.max_rate_mbps)


@dataclass(frozen=True)
class SglChannel:
    """SGL rate: fixed (the paper's simulations) or Shannon's B log2(1 + SNR) with free-space loss."""

    model: str
    fixed_rate_mbps: float
    tx_power_w: float
    frequency_hz: float
    bandwidth_hz: float
    tx_gain_dbi: float
    rx_gain_dbi: float
    propagation_loss_db: float
    noise_temperature_k: float

    def rate_mbps(self, slant_range_km: torch.Tensor) -> torch.Tensor:
        if self.model == "fixed":
            return torch.full_like(slant_range_km, self.fixed_rate_mbps)
        loss = (4.0 * math.pi * slant_range_km * self.frequency_hz / SPEED_OF_LIGHT_KM_S) ** 2
        gains = 10.0 ** ((self.tx_gain_dbi + self.rx_gain_dbi - self.propagation_loss_db) / 10.0)
        noise_w = BOLTZMANN_J_K * self.noise_temperature_k * self.bandwidth_hz
        snr = self.tx_power_w * gains / (noise_w * loss)
        return self.bandwidth_hz * torch.log2(1.0 + snr) / 1.0e6
