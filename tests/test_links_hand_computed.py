"""SRR's theta_max, link feasibility and the link budgets against values worked out by hand."""

from __future__ import annotations

import math

import pytest
import torch

from hicms.config import LinkConfig, SglConfig, shipped
from hicms.physics.links import LinkBudget, SglChannel, geocentric_angle_rad, srr_feasible, theta_max_rad

CLEARANCE_KM = 6378.137 + 80.0  # Earth radius + the default atmosphere margin


def km(*values: float) -> torch.Tensor:
    return torch.tensor(values, dtype=torch.float64)


def on_equator(radius_km: float, angle_rad: float) -> torch.Tensor:
    return km(radius_km * math.cos(angle_rad), radius_km * math.sin(angle_rad), 0.0)


def closest_approach_km(r1: torch.Tensor, r2: torch.Tensor) -> float:
    """Distance from the Earth's centre to the segment r1-r2."""
    d = r2 - r1
    s = float((-(r1 @ d) / (d @ d)).clamp(0.0, 1.0))
    return float(torch.linalg.vector_norm(r1 + s * d))


@pytest.mark.parametrize(
    ("r1", "r2", "expected"),
    [
        (7000.0, 7000.0, 2.0 * math.acos(6458.137 / 7000.0)),  # 0.792105 rad = 45.38 deg
        (42164.0, 42164.0, 2.0 * math.acos(6458.137 / 42164.0)),  # GEO pair: 2.834048 rad = 162.38 deg
        (7000.0, 42164.0, math.acos(6458.137 / 7000.0) + math.acos(6458.137 / 42164.0)),
        (6458.137, 6458.137, 0.0),  # on the clearance sphere: no line of sight at all
    ],
)
def test_theta_max_hand_cases(r1, r2, expected):
    assert float(theta_max_rad(km(r1), km(r2), CLEARANCE_KM)) == pytest.approx(expected, abs=1e-12)


def test_theta_max_literals():
    def theta(r1: float, r2: float) -> float:
        return float(theta_max_rad(km(r1), km(r2), CLEARANCE_KM))

    assert theta(7000.0, 7000.0) == pytest.approx(0.7921052208, abs=1e-9)
    assert theta(42164.0, 42164.0) == pytest.approx(2.8340478832, abs=1e-9)
    # below the clearance radius the arccos is clamped: no line of sight, not a NaN
    assert theta(6400.0, 7000.0) == pytest.approx(math.acos(6458.137 / 7000.0))


@pytest.mark.parametrize(("r1", "r2"), [(7000.0, 7000.0), (7000.0, 42164.0), (26560.0, 42164.0)])
def test_srr_feasibility_just_inside_and_outside_the_limit(r1, r2):
    limit = float(theta_max_rad(km(r1), km(r2), CLEARANCE_KM))
    origin = on_equator(r1, 0.0)
    inside, outside = on_equator(r2, limit - 1e-6), on_equator(r2, limit + 1e-6)
    assert bool(srr_feasible(origin, inside, CLEARANCE_KM))
    assert not bool(srr_feasible(origin, outside, CLEARANCE_KM))
    # at theta_max the line of sight grazes the clearance sphere: the geometry SRR stands for
    assert closest_approach_km(origin, inside) > CLEARANCE_KM > closest_approach_km(origin, outside)
    assert closest_approach_km(origin, on_equator(r2, limit)) == pytest.approx(CLEARANCE_KM, abs=1e-6)


def test_srr_is_vectorized_over_slots_and_links():
    angles = torch.linspace(0.0, math.pi, 181, dtype=torch.float64)
    r2 = torch.stack((7000.0 * torch.cos(angles), 7000.0 * torch.sin(angles), torch.zeros_like(angles)), -1)
    r1 = on_equator(7000.0, 0.0).expand_as(r2)
    feasible = srr_feasible(r1.reshape(1, 181, 3), r2.reshape(1, 181, 3), CLEARANCE_KM)
    assert feasible.shape == (1, 181)
    # 1-degree steps: feasible up to 45 deg (theta_max = 45.38 deg), not from 46 deg
    assert feasible[0, :46].all() and not feasible[0, 46:].any()


def test_geocentric_angle_is_exact_at_small_angles():
    angle = geocentric_angle_rad(on_equator(7000.0, 0.0), on_equator(7000.0, 1e-9))
    assert float(angle) == pytest.approx(1e-9, rel=1e-6)


def test_isl_budget_at_a_hand_computed_range():
    # 20 W, 35 + 35 dBi, 26 GHz, 500 K, Eb/N0 9.6 dB, 3 dB margin, at 3500 km:
    # FSPL = 20 log10(4 pi 3.5e6 m 26e9 Hz / c) = 191.629 dB, k T = -201.609 dBW/Hz, P = 13.010 dBW
    # rate = 13.010 + 70 - 191.629 + 201.609 - 12.6 = 80.391 dB(bit/s) = 109.42 Mbps
    fspl_db = 20.0 * math.log10(4.0 * math.pi * 3.5e6 * 26.0e9 / 299792458.0)
    rate_db = 10.0 * math.log10(20.0) + 70.0 - fspl_db - 10.0 * math.log10(1.380649e-23 * 500.0) - 12.6
    assert 10.0 ** (rate_db / 10.0) / 1e6 == pytest.approx(109.42, abs=0.01)
    budget = shipped(LinkConfig, "config.yaml", "links")  # the values of the hand computation
    assert float(budget.rate_mbps(km(3500.0))) == pytest.approx(10.0 ** (rate_db / 10.0) / 1e6, rel=1e-9)
    # the documented knees: 160 Mbps at ~2,900 km, 80 Mbps at ~4,100 km; clipped beyond them
    assert float(budget.rate_mbps(km(2894.0))) == pytest.approx(160.0, abs=0.1)
    assert float(budget.rate_mbps(km(4093.0))) == pytest.approx(80.0, abs=0.1)
    assert budget.rate_mbps(km(500.0, 40000.0)).tolist() == [160.0, 80.0]


def test_sgl_channel_fixed_and_shannon():
    assert shipped(SglConfig, "config.yaml", "sgl").rate_mbps(km(1000.0, 3000.0)).tolist() == [60.0, 60.0]
    # Shannon, X band at 2000 km: 20 W, 6 + 45 dBi, 3 dB loss, 300 K, 20 MHz
    fspl = (4.0 * math.pi * 2.0e6 * 8.2e9 / 299792458.0) ** 2
    snr = 20.0 * 10.0 ** ((6.0 + 45.0 - 3.0) / 10.0) / (1.380649e-23 * 300.0 * 20.0e6 * fspl)
    expected = 20.0e6 * math.log2(1.0 + snr) / 1e6
    assert float(
        shipped(SglConfig, "config.yaml", "sgl", model="shannon").rate_mbps(km(2000.0))
    ) == pytest.approx(expected, rel=1e-9)


def test_the_config_sections_are_the_physics_objects():
    """A run's typed links and sgl sections are the physics' budget and channel themselves: the values the
    contact plan uses are the composed ones, with nothing in between."""
    from hicms.config import compose, plan_config

    plan = plan_config(compose(["sgl.fixed_rate_mbps=25", "links.margin_db=4.5"]))
    assert isinstance(plan.links, LinkBudget) and isinstance(plan.sgl, SglChannel)
    assert plan.sgl.rate_mbps(km(1000.0)).tolist() == [25.0]
    assert (plan.links.margin_db, plan.links.min_rate_mbps) == (4.5, 80.0)
