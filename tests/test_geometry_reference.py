"""The contact plan's geometry against skyfield/sgp4: positions, elevations, SGL visibility and sunlight.

Measured on the K = 3 plan (2022-10-15T04:00Z, 216 x 100 s, J2 propagator): the Earth-fixed position error
is at most 17.1 km in LEO (D1, D2; median 12.0 km) and 29.5 km for D3's deep-space orbits (median 15.5 km).
Without sgp4's J3 long-period terms the LEO error drops to about 6 km: most of it is physics our J2-secular
model leaves out, not a frame error. Elevations differ by at most 1.1 deg (LEO passes overhead), 0.09 deg
for D3; SGL visibility agrees on 99.98 % of the [T, N, G] entries. TLE satellites, propagated by the same
sgp4, agree to 164 m, all of it the plan's use of UTC for UT1 (UT1 - UTC = +0.086 s in November 2025);
corrected for that, to millimetres. Sunlight seconds differ by 0.06 s a slot on average (at most 11 s in one
slot, at a slow MEO shadow crossing).
"""

from __future__ import annotations

import numpy as np
import pytest
import torch
from skyfield.api import EarthSatellite, wgs84
from skyfield.framelib import itrs
from skyfield_reference import satrecs_from_elements, skyfield_satellites, skyfield_times, timescale

from hicms.config import compose, plan_config, resolve_data_path
from hicms.network.contact_plan import build_contact_plan
from hicms.physics.constants import EARTH_ROTATION_RAD_S
from hicms.physics.orbits import _eccentric_anomaly, propagate_elements, read_tle_file

# sgp4 switches to its deep-space theory (lunisolar terms) at periods of 225 min and longer
DEEP_SPACE_PERIOD_MIN = 225.0
EARTH_RADIUS_KM = 6378.137


@pytest.fixture(scope="module")
def plan():
    return build_contact_plan(plan_config(compose(["scenario=k3"])))


@pytest.fixture(scope="module")
def ts():
    return timescale()


@pytest.fixture(scope="module")
def satellites(plan, ts):
    return skyfield_satellites(plan.sat_elements.numpy(), plan.epoch, ts)


@pytest.fixture(scope="module")
def slot_times(plan, ts):
    return skyfield_times(ts, plan.epoch, np.arange(plan.n_slots) * plan.slot_s)


@pytest.fixture(scope="module")
def deep_space(plan):
    """[N] bool: satellites that sgp4 propagates with its deep-space theory."""
    a = plan.sat_elements[:, 0].numpy()
    period_min = 2.0 * np.pi * np.sqrt(a**3 / 398600.4418) / 60.0
    return period_min >= DEEP_SPACE_PERIOD_MIN


def test_reference_satellites_carry_our_semi_major_axis(plan):
    satrecs = satrecs_from_elements(plan.sat_elements.numpy(), plan.epoch)
    axis_km = np.array([s.a * s.radiusearthkm for s in satrecs])
    # WGS72's mu differs from WGS84's by 1e-6: a few metres of axis at equal mean motion
    np.testing.assert_allclose(axis_km, plan.sat_elements[:, 0].numpy(), atol=0.01)


def test_ecef_positions_match_sgp4(plan, satellites, slot_times, deep_space):
    ref = np.stack([sat.at(slot_times).frame_xyz(itrs).km.T for sat in satellites], axis=1)  # [T, N, 3]
    err = np.linalg.norm(plan.sat_pos_ecef_km.numpy() - ref, axis=-1)
    near, deep = err[:, ~deep_space], err[:, deep_space]
    print(
        f"\nECEF error near-Earth: max {near.max():.2f} km, median {np.median(near):.2f} km; "
        f"deep space: max {deep.max():.2f} km, median {np.median(deep):.2f} km"
    )
    assert near.max() < 25.0 and np.median(near) < 15.0
    assert deep.max() < 40.0 and np.median(deep) < 22.0


def test_elevations_and_visibility_match_skyfield(plan, satellites, slot_times, deep_space):
    stations = [
        wgs84.latlon(s.latitude_deg, s.longitude_deg, elevation_m=s.altitude_m) for s in plan.stations
    ]
    ref = np.empty(tuple(plan.elevation_deg.shape))
    for n, sat in enumerate(satellites):
        for g, station in enumerate(stations):
            alt, _, _ = (sat - station).at(slot_times).altaz()
            ref[:, n, g] = alt.degrees
    err = np.abs(plan.elevation_deg.numpy() - ref)
    print(
        f"\nelevation error near-Earth: max {err[:, ~deep_space].max():.3f} deg, "
        f"median {np.median(err[:, ~deep_space]):.4f}; deep space: max {err[:, deep_space].max():.3f} deg"
    )
    assert err[:, ~deep_space].max() < 2.0 and np.median(err[:, ~deep_space]) < 0.1
    assert err[:, deep_space].max() < 0.3

    ref_visible = ref >= plan.elevation_mask_deg
    agreement = (ref_visible == plan.sgl_visible.numpy()).mean()
    print(f"SGL visibility agreement {agreement:.5%} over {ref.size} entries, {ref_visible.sum()} visible")
    assert ref_visible.sum() > 10_000  # the agreement is not that of an empty sky
    assert agreement >= 0.995


def test_tle_domain_matches_skyfield_from_the_same_lines(ts):
    overrides = ["scenario=k4_gps_tle", "scenario.epoch_utc=2025-11-21T00:00:00Z", "time.n_slots=72"]
    plan = build_contact_plan(plan_config(compose(overrides)))
    d4 = (plan.topology.sat_domain == plan.domain_names.index("D4")).numpy()
    # the plan's satellites in its own (plane-major) order: the lines it records for each, which must be the
    # file's
    tles = [tuple(text.split("\n")) for text in np.array(plan.sat_tle)[d4]]
    assert sorted(tles) == sorted(read_tle_file(resolve_data_path(plan.domains[3].constellation.tle_file)))
    times = skyfield_times(ts, plan.epoch, np.arange(plan.n_slots) * plan.slot_s)
    ref = np.stack(
        [EarthSatellite(l1, l2, name, ts).at(times).frame_xyz(itrs).km.T for name, l1, l2 in tles], axis=1
    )
    ours = plan.sat_pos_ecef_km[:, d4].numpy()
    err = np.linalg.norm(ours - ref, axis=-1)
    # the plan takes UTC as UT1; turning the Earth on by UT1 - UTC (+0.086 s here) leaves metres
    angle = times.dut1[:, None] * EARTH_ROTATION_RAD_S
    cos, sin = np.cos(angle), np.sin(angle)
    ours_ut1 = np.stack(
        (cos * ours[..., 0] + sin * ours[..., 1], -sin * ours[..., 0] + cos * ours[..., 1], ours[..., 2]),
        axis=-1,
    )
    err_ut1 = np.linalg.norm(ours_ut1 - ref, axis=-1)
    print(
        f"\nTLE domain ECEF error: max {err.max() * 1000:.1f} m; with UT1: max {err_ut1.max() * 1000:.3f} m"
    )
    assert err.max() < 1.0
    assert err_ut1.max() < 0.02


def sunlit_seconds_reference(
    position_gcrs_km: np.ndarray, sun_gcrs_km: np.ndarray, slot_samples: int
) -> np.ndarray:
    """Seconds of sunlight per slot from 1 s samples: lit iff the segment satellite-sun misses the Earth."""
    to_sun = sun_gcrs_km - position_gcrs_km
    along = np.clip(-(position_gcrs_km * to_sun).sum(-1) / (to_sun * to_sun).sum(-1), 0.0, 1.0)
    closest_km = np.linalg.norm(position_gcrs_km + along[:, None] * to_sun, axis=-1)
    return (closest_km > EARTH_RADIUS_KM).reshape(-1, slot_samples).sum(1).astype(np.float64)


def test_sunlit_seconds_match_skyfield_and_astropy_sun(plan, satellites, ts):
    from astropy import units
    from astropy.coordinates import get_sun
    from astropy.time import Time
    from astropy.utils import iers

    iers.conf.auto_download = False
    slot_samples = int(plan.slot_s)
    seconds = np.arange(plan.n_slots * slot_samples) + 0.5  # 1 s samples at their midpoints
    sun = get_sun(Time(plan.epoch) + seconds * units.s).cartesian.xyz.to(units.km).value.T
    times = skyfield_times(ts, plan.epoch, seconds)
    domain = plan.topology.sat_domain.numpy()
    # four satellites of each domain, spread over its planes
    sample = np.concatenate(
        [
            np.flatnonzero(domain == k)[np.linspace(0, n_k - 1, 4).astype(int)]
            for k, n_k in enumerate(np.bincount(domain))
        ]
    )
    ref = np.stack(
        [sunlit_seconds_reference(satellites[n].at(times).position.km.T, sun, slot_samples) for n in sample],
        axis=1,
    )  # [T, S]
    err = np.abs(plan.sunlit_s[:, sample].numpy() - ref)
    partial = (ref > 0) & (ref < plan.slot_s)
    print(
        f"\nsunlit seconds error: mean {err.mean():.3f} s a slot, max {err.max():.2f} s; "
        f"{(ref < plan.slot_s).sum()} slots with shadow, "
        f"mean error there {err[ref < plan.slot_s].mean():.2f} s"
    )
    assert (ref < plan.slot_s).sum() > 200 and partial.sum() > 30  # the sample does cross the shadow
    assert err.mean() <= 10.0
    assert err[partial].mean() <= 5.0
    # slots wholly in sunlight or in shadow are classified alike, up to a crossing within a second of the edge
    whole = (ref == 0) | (ref == plan.slot_s)
    print(f"whole slots: {whole.sum()}, max error there {err[whole].max():.2f} s")
    assert err[whole].max() <= 1.0


def test_keplers_equation_is_solved_for_the_eccentric_orbits_only_and_exactly():
    """Newton's iterations leave a circular orbit at E = M bit for bit, so skipping them there changes
    nothing; a batch mixing both gives each orbit what it gets alone, and E - e sin E = M holds."""
    mean = torch.linspace(0.0, 6.28, 97, dtype=torch.float64)[:, None]
    assert torch.equal(_eccentric_anomaly(mean, torch.zeros_like(mean)), mean)
    elements = np.array(
        [
            [7000.0, 0.0, 53.0, 10.0, 0.0, 5.0],
            [26560.0, 0.7, 63.4, 40.0, 270.0, 0.0],
            [7200.0, 0.01, 98.0, 0, 90, 1],
        ]
    )
    times = torch.arange(0.0, 86400.0, 600.0, dtype=torch.float64)
    together = propagate_elements(elements, times, j2=True)
    for n in range(len(elements)):
        assert torch.equal(together[:, n], propagate_elements(elements[n : n + 1], times, j2=True)[:, 0])
    e = torch.full_like(mean, 0.7)
    ecc = _eccentric_anomaly(mean, e)
    assert torch.allclose(ecc - e * torch.sin(ecc), mean, rtol=0, atol=1e-12)


def test_the_plan_is_the_same_bit_for_bit_whatever_its_chunks(monkeypatch):
    """A large plan is propagated, reduced to sunlit seconds and turned into elevations in chunks of slots;
    positions in chunks of 3 and of 7 slots (elevations one slot at a time) give the plan of one chunk, every
    tensor bit for bit."""
    import hicms.network.contact_plan as contact_plan

    cfg = plan_config(compose(["scenario=k3", "time.n_slots=24"]))
    whole = build_contact_plan(cfg)
    fields = (
        "sat_pos_eci_km",
        "sat_pos_ecef_km",
        "elevation_deg",
        "sgl_rate_mbps",
        "sunlit_s",
        "link_rate_mbps",
    )
    for slots in (3, 7):
        monkeypatch.setattr(contact_plan, "SAMPLES_PER_CHUNK", whole.n_sats * slots)
        chunked = build_contact_plan(cfg)
        for name in fields:
            assert torch.equal(getattr(chunked, name), getattr(whole, name)), name
