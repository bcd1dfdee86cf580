"""Contact-plan speed (``make bench``): the K = 6 plan against a skyfield reference (the mega-constellations' plans:
``bench_scale.py``).

The reference computes what the plan's consumers need from the same elements with skyfield: Earth-fixed
positions at every slot start, SGL visibility from every station (``(sat - station).at(t).altaz()``) and SRR
feasibility of every ISL/IDL, each satellite vectorized over the slots. Our plan does that and also sunlight,
rates and the topology.

torch's CPU kernels run on all cores by default; when another process keeps a core busy, their threads wait
on each other and small-tensor work such as the K = 6 plan slows down many times, so the plan is also timed on
one thread, and the load average is printed with the table.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
import torch

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))  # the skyfield reference the tests check the geometry against

from skyfield.api import wgs84  # noqa: E402
from skyfield.framelib import itrs  # noqa: E402
from skyfield_reference import skyfield_satellites, skyfield_times, timescale  # noqa: E402

from hicms.config import compose, plan_config  # noqa: E402
from hicms.network.contact_plan import ContactPlan, build_contact_plan  # noqa: E402
from hicms.physics.constants import EARTH_RADIUS_KM  # noqa: E402

TARGET_K6_S = 2.0
REPEATS = 3


def best_of(repeats: int, fn):
    """(best wall time in s, last result) of ``repeats`` calls."""
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def skyfield_reference(plan: ContactPlan) -> dict[str, np.ndarray]:
    """Positions [T, N, 3], SGL visibility [T, N, G] and link feasibility [T, E], computed with skyfield."""
    ts = timescale()
    times = skyfield_times(ts, plan.epoch, np.arange(plan.n_slots) * plan.slot_s)
    satellites = skyfield_satellites(plan.sat_elements.numpy(), plan.epoch, ts)
    stations = [
        wgs84.latlon(s.latitude_deg, s.longitude_deg, elevation_m=s.altitude_m) for s in plan.stations
    ]
    inertial, earth_fixed = [], []
    visible = np.empty((plan.n_slots, plan.n_sats, len(stations)), dtype=bool)
    for n, sat in enumerate(satellites):
        position = sat.at(times)
        inertial.append(position.position.km.T)
        earth_fixed.append(position.frame_xyz(itrs).km.T)
        for g, station in enumerate(stations):
            altitude, _, _ = (sat - station).at(times).altaz()
            visible[:, n, g] = altitude.degrees >= plan.elevation_mask_deg
    r = np.stack(inertial, axis=1)
    edges = plan.topology.edges.numpy()
    r1, r2 = r[:, edges[:, 0]], r[:, edges[:, 1]]
    n1, n2 = np.linalg.norm(r1, axis=-1), np.linalg.norm(r2, axis=-1)
    angle = np.arctan2(np.linalg.norm(np.cross(r1, r2), axis=-1), (r1 * r2).sum(-1))
    clearance = EARTH_RADIUS_KM + plan.los_margin_km
    theta_max = np.arccos(np.minimum(clearance / n1, 1.0)) + np.arccos(np.minimum(clearance / n2, 1.0))
    return {
        "pos_ecef_km": np.stack(earth_fixed, axis=1),
        "sgl_visible": visible,
        "link_feasible": angle <= theta_max,
    }


def main() -> None:
    cfg = plan_config(compose(["scenario=k6"]))
    build_contact_plan(cfg)  # warm-up
    threads = torch.get_num_threads()
    ours_s, plan = best_of(REPEATS, lambda: build_contact_plan(cfg))
    torch.set_num_threads(1)
    one_thread_s, _ = best_of(REPEATS, lambda: build_contact_plan(cfg))
    torch.set_num_threads(threads)
    ref_s, ref = best_of(REPEATS, lambda: skyfield_reference(plan))
    pos_err = np.linalg.norm(plan.sat_pos_ecef_km.numpy() - ref["pos_ecef_km"], axis=-1)
    vis_agree = (plan.sgl_visible.numpy() == ref["sgl_visible"]).mean()
    link_agree = (plan.link_feasible.numpy() == ref["link_feasible"]).mean()

    rows = [
        (
            f"K=6 plan, hicms (torch, CPU, {threads} threads)",
            f"{ours_s:.3f}",
            f"best of {REPEATS}; {plan.n_sats} sats, {plan.n_stations} stations, "
            f"{plan.topology.edges.shape[0]} links, {plan.n_slots} slots; "
            f"target < {TARGET_K6_S:g} s: {'met' if ours_s < TARGET_K6_S else 'MISSED'}",
        ),
        ("K=6 plan, hicms (torch, CPU, 1 thread)", f"{one_thread_s:.3f}", f"best of {REPEATS}"),
        (
            "K=6 reference, skyfield/sgp4",
            f"{ref_s:.3f}",
            f"best of {REPEATS}; positions + SGL visibility + SRR feasibility only",
        ),
        (
            "ratio reference / hicms",
            f"{ref_s / ours_s:.1f}x",
            f"{ref_s / one_thread_s:.1f}x against hicms on 1 thread",
        ),
        (
            "K=6 agreement",
            "",
            f"ECEF max {pos_err.max():.1f} km, median {np.median(pos_err):.1f} km; visibility {vis_agree:.4%}; "
            f"SRR {link_agree:.4%}",
        ),
    ]
    width = max(len(r[0]) for r in rows)
    print("load average (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))
    print(f"{'case':<{width}}  {'time_s':>8}  notes")
    for name, seconds, note in rows:
        print(f"{name:<{width}}  {seconds:>8}  {note}")


if __name__ == "__main__":
    main()
