"""The LP upper bound (hicms.bound), the exact ILP and the CGR baseline (hicms.algorithms.cgr).

Hand-built cases use the three-satellite world of ``tiny_scenarios``: satellites 0 (D1, CS) and 1 (D1, NCS)
share ISL 0-1 (flat choice 2), satellite 0 has IDL 0-2 (flat choice 5) to satellite 2 (D2, CS); one station.
tau = 100 s, so a link of R Mbps carries R / 10 Gbit a slot; sending V Gbit at R Mbps costs
V * 1000 / R * 20 W, receiving it V * 1000 / R * 10 W; E_o = 500 J a slot; harvest 20 W * sunlit seconds.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import torch
from tiny_scenarios import (
    DOWN,
    IDL,
    TinyDomain,
    advance,
    metric,
    missions,
    one_intra_op_thread,  # noqa: F401 (autouse fixture)
    tiny_env,
    tiny_plan,
)

from hicms.algorithms import ALGORITHMS, build_agent
from hicms.algorithms.cgr import CgrPolicy
from hicms.bound import (
    BoundConfig,
    arc_program,
    bound_config,
    certified_bound,
    episode_bound,
    episode_missions,
    group_missions,
    initial_battery_j,
    window_slots,
)
from hicms.config import ConfigError, compose, plan_config, shipped
from hicms.env.cms_env import env_from_config
from hicms.network.contact_plan import build_contact_plan

# column generation from each source's fastest route alone; tests of the residual start set its passes
LP = shipped(BoundConfig, "config.yaml", "bound", method="paths", residual_passes=0)
ARCS = replace(LP, method="arcs", solver="simplex")
F, T = False, True
D1_SHORT = TinyDomain("CM", volume_gbit=1.0, survival_slots=3)


def five_at_zero() -> dict[str, list[int]]:
    return missions((5, 0, 0, 0))  # five D1 missions at satellite 0 in slot 0: they may move in slots 0, 1, 2


def hand_case(name: str):
    """(plan, missions, setup edits, hand-computed optimum)."""
    over_isl = dict(isl=True, isl_rate_mbps=100.0, d1=D1_SHORT)
    sat1_sees_1_2 = [[F, F, F], [F, T, F], [F, T, F], [F, F, F]]
    if name == "downlink_capacity":
        # slot 0: all five cross the ISL (10 Gbit); slots 1, 2: satellite 1 downlinks 2 each (20 Mbps): 4
        return tiny_plan(4, visible=sat1_sees_1_2, sgl_rate_mbps=20.0, **over_isl), five_at_zero(), {}, 4
    if name == "storage":
        # satellite 1 stores 1 Gbit: it holds one mission at each slot start, so it downlinks one in slots
        # 1 and 2: 2
        return (
            tiny_plan(4, visible=sat1_sees_1_2, sgl_rate_mbps=20.0, **over_isl),
            five_at_zero(),
            {"ncs_storage_gbit": 1.0},
            2,
        )
    if name == "energy":
        # satellite 1: E_max 4 kJ, eta 0.5 (E_min 2 kJ), full again at slot 1 (harvest 2 kJ): headroom
        # 4000 - 500 - 2000 = 1500 J, a downlink at 40 Mbps costs 500 J a mission: 3 of the five
        plan = tiny_plan(3, visible=[[F, F, F], [F, T, F], [F, F, F]], sgl_rate_mbps=40.0, **over_isl)
        return plan, five_at_zero(), {"ncs_battery_kj": 4.0, "depth_of_discharge": 0.5}, 3
    if name == "deadline":
        # satellite 1 sees the station in slot 3, one slot after the missions' last: none can be completed
        plan = tiny_plan(4, visible=[[F, F, F], [F, F, F], [F, F, F], [F, T, F]], **over_isl)
        return plan, five_at_zero(), {}, 0
    if name == "idl_route":
        # the same, with IDL 0-2 and satellite 2 seeing the station in slot 1: all five go 0 -> 2 -> station
        plan = tiny_plan(4, visible=[[F, F, F], [F, F, T], [F, F, F], [F, T, F]], idl=True, **over_isl)
        return plan, five_at_zero(), {}, 5
    raise KeyError(name)


HAND_CASES = ("downlink_capacity", "storage", "energy", "deadline", "idl_route")


def completed_by(policy, env, seed: int | None = None) -> int:
    """Completed missions of one episode of ``policy``; the env checks every action against its mask."""
    td = env.reset() if seed is None else env.reset(seed=seed)
    with torch.no_grad():
        for _ in range(env.plan.n_slots):
            td = env.step(policy(td))["next"]
    return int(td["metrics", "completed"][0])


@pytest.mark.parametrize("name", HAND_CASES)
def test_bound_equals_hand_computed_optimum(name):
    plan, scripted, edits, optimum = hand_case(name)
    env, _ = tiny_env(plan, scripted, **edits)
    for cfg in (LP, ARCS):
        assert episode_bound(env, cfg)["bound_completed"] == pytest.approx(optimum, abs=1e-6), cfg.method
    exact = episode_bound(env, LP, integer=True)
    assert exact["status"] == "Optimal"
    assert exact["objective"] == pytest.approx(optimum, abs=1e-6)
    assert completed_by(CgrPolicy(env), env) <= optimum


def test_cgr_takes_the_idl_route_of_earliest_delivery():
    """Via ISL 0-1 the missions would reach a station in slot 3, after their deadline; via IDL 0-2, slot 1."""
    plan, scripted, _, _ = hand_case("idl_route")
    env, td = tiny_env(plan, scripted)
    policy = CgrPolicy(env)
    assert policy.routes.slot[0, 0] == 1 and policy.routes.choice[0, 0] == IDL
    td = policy(td)
    assert td["cs", "action"][0, 0] == IDL  # the CS group is satellites 0 and 2
    td = env.step(td)["next"]
    assert metric(td, "completed") == 0
    td = policy(td)
    assert td["cs", "action"][0, 1] == DOWN  # slot 1: satellite 2 downlinks all five (60 Mbps: 6 Gbit)
    td = env.step(td)["next"]
    assert metric(td, "completed") == 5 and metric(td, "completed_by_deliverer") == [0, 5]


def test_cgr_completes_along_the_only_route_and_matches_the_optimum():
    plan, scripted, _, optimum = hand_case("downlink_capacity")
    env, td = tiny_env(plan, scripted)
    td = advance(env, td, [2, 2, 6])  # slot 0 by hand: both D1 satellites over ISL 0-1, satellite 2 holds
    assert metric(td, "completed") == 0
    assert completed_by(CgrPolicy(env), env) == optimum


# ----------------------------------------------------------------------------------------- random scenarios
SMALL = [
    "scenario=k2",
    "time.n_slots=6",
    "scenario.domains.D1.missions.common_total=25",
    "scenario.domains.D2.missions.common_total=10",
    "resources.ncs_storage_gbit=3",
    "resources.cs_storage_gbit=4",
    "resources.ncs_battery_kj=4",
    "resources.cs_battery_kj=6",
]


@pytest.fixture(scope="module")
def small_plan():
    return build_contact_plan(plan_config(compose(SMALL)))


@pytest.mark.parametrize(("mode", "seed"), [("common", 0), ("burst", 1)])
def test_bound_ge_ilp_ge_every_algorithm(small_plan, mode, seed):
    overrides = [*SMALL, f"mode={mode}", f"seed={seed}"]
    env = env_from_config(compose(overrides), plan=small_plan, batch_size=1, seed=seed)
    env.reset(seed=seed)
    lp = episode_bound(env, LP)
    arcs = episode_bound(env, ARCS)
    ilp = episode_bound(env, LP, integer=True)
    assert ilp["status"] == "Optimal"
    assert lp["bound_completed"] == pytest.approx(arcs["bound_completed"], abs=0.02)  # the same relaxation
    assert lp["bound_completed"] >= ilp["objective"] - 1e-6
    results = {"random": completed_by(env.rand_action, env, seed)}
    for name in ALGORITHMS:
        cfg = compose([*overrides, f"algorithm={name}"])
        algo_env = env_from_config(cfg, plan=small_plan, batch_size=1, seed=seed)
        results[name] = completed_by(build_agent(cfg, algo_env).policy, algo_env, seed)
    assert all(v <= ilp["objective"] + 1e-6 for v in results.values()), (ilp["objective"], results)
    assert results["cgr"] >= results["random"]


@pytest.mark.parametrize("smoothing", [0.5, 0.8])
def test_smoothed_column_generation_certifies_the_same_relaxation(small_plan, smoothing):
    """Routes priced at smoothed duals: every certificate is still a bound, and the stop leaves it within
    ``bound.gap`` of the master (the relaxation's optimum lies between them)."""
    env = env_from_config(compose([*SMALL, "mode=burst"]), plan=small_plan, batch_size=1, seed=1)
    env.reset(seed=1)
    exact = episode_bound(env, ARCS)["objective"]
    smoothed = episode_bound(env, replace(LP, smoothing=smoothing))
    assert smoothed["status"].startswith("Optimal, converged")
    assert exact - 1e-6 <= smoothed["bound_completed"] <= smoothed["objective"] + LP.gap + 1e-6
    assert all(cert >= exact - 1e-6 for _, _, cert in smoothed["rounds"])


def test_a_relative_gap_stops_early_with_a_certified_bound(small_plan):
    env = env_from_config(compose([*SMALL, "mode=burst"]), plan=small_plan, batch_size=1, seed=1)
    env.reset(seed=1)
    exact = episode_bound(env, ARCS)["objective"]
    full = episode_bound(env, LP)
    early = episode_bound(env, replace(LP, rel_gap=0.05))
    assert len(early["rounds"]) < len(full["rounds"])
    assert exact - 1e-6 <= early["bound_completed"] <= early["objective"] / (1 - 0.05) + 1e-6


def test_an_interior_point_master_certifies_the_same_relaxation(small_plan):
    """``bound.master=ipx``: the master's duals come from an interior point without crossover; each
    certificate is still a bound, and the converged bound lies within ``bound.gap`` of the exact optimum."""
    env = env_from_config(compose([*SMALL, "mode=burst"]), plan=small_plan, batch_size=1, seed=1)
    env.reset(seed=1)
    exact = episode_bound(env, ARCS)["objective"]
    central = episode_bound(env, replace(LP, master="ipx"))
    assert central["status"].startswith("Optimal, converged")
    assert exact - 1e-6 <= central["bound_completed"] <= exact + LP.gap + 1e-6
    assert all(cert >= exact - 1e-6 for _, _, cert in central["rounds"])


def test_link_prices_certify_where_downlinks_are_scarce():
    """Where downlinks are scarce (5 Mbps, storage ample) the first master's duals leave most missions a route
    around its priced links; the links' own prices bring the certificate far below the count of missions
    with a route, every step's certificate is a bound, and column generation ends at the same optimum in
    fewer rounds. Where links do not bind the warm start gives up after ``ABANDON_AFTER`` steps."""
    from hicms.bound.paths import ABANDON_AFTER

    env = scarce_downlinks()
    exact = episode_bound(env, ARCS)["objective"]
    cold = episode_bound(env, replace(LP, link_price_steps=0))
    warm = episode_bound(env, replace(LP, link_price_steps=100))
    steps = warm["link_price_steps"]
    assert len(steps) == 100 and min(steps) >= exact - 1e-6
    # at y = 0 nothing is priced: the certificate counts every mission with a route
    assert warm["generated"] >= steps[0] > 2.5 * exact > min(steps)
    for result in (cold, warm):
        assert result["status"].startswith("Optimal, converged")
        assert exact - 1e-6 <= result["bound_completed"] <= result["objective"] + LP.gap + 1e-6
    assert len(warm["rounds"]) < len(cold["rounds"])
    # with a residual start, whose first master certifies far less than the missions with a route, the warm
    # start runs all its steps and the solve ends at the same optimum
    both = episode_bound(env, replace(LP, link_price_steps=100, residual_passes=6))
    assert len(both["link_price_steps"]) == 100 and both["rounds"][0][2] < 0.8 * steps[0]
    assert both["status"].startswith("Optimal, converged")
    assert exact - 1e-6 <= both["bound_completed"] <= both["objective"] + LP.gap + 1e-6
    # an interior-point master converges to the same optimum
    central = episode_bound(env, replace(LP, master="ipx"))
    assert central["status"].startswith("Optimal, converged")
    assert exact - 1e-6 <= central["bound_completed"] <= central["objective"] + LP.gap + 1e-6

    # where storage, not the links, binds, no step certifies below the missions with a route: it gives up
    loose = episode_bound(scarce_env(40, None), replace(LP, link_price_steps=100))
    assert len(loose["link_price_steps"]) == ABANDON_AFTER
    assert min(loose["link_price_steps"]) >= loose["link_price_steps"][0]


def residual_start(env, passes: int):
    """Residual routing on the env's episode, with the sources and tables it routed."""
    from hicms.bound.paths import fastest_costs, residual_routes
    from hicms.bound.program import INF, ProgramBuilder, add_coupling, mission_sources

    tables = env.episode_tables(0)
    t_slots, n_sats = tables.feasible.shape[:2]
    sources = mission_sources(episode_missions(env.missions, 0, t_slots), env.classes, t_slots, n_sats)
    b = ProgramBuilder()
    b.add_rows(-INF, sources.count, sources.n_sources)
    cp = add_coupling(b, tables, initial_battery_j(env))
    fastest = fastest_costs(cp, tables, b.n_rows)
    routes, flows = residual_routes(tables, sources, cp, b.program().row_hi, fastest, passes)
    return tables, sources, routes, flows


@pytest.mark.parametrize("name", ["downlink_capacity", "storage"])
def test_residual_routing_books_the_hand_computed_optimum(name):
    """downlink_capacity: the first pass books 2 missions over slot 1's downlink, the second finds it full
    and books 2 more over slot 2's, the third finds no room before the deadline: 4. storage: satellite 1
    holds 1 Gbit, one mission per slot start: 1 + 1. The master starts at the optimum and stops at once."""
    plan, scripted, edits, optimum = hand_case(name)
    env, _ = tiny_env(plan, scripted, **edits)
    _, _, routes, flows = residual_start(env, passes=3)
    assert flows == pytest.approx([optimum / 2, optimum / 2], abs=1e-9)  # one route a pass
    assert routes.t[routes.c == 0].tolist() == [1, 2]  # the second downlinks a slot later
    one_pass = residual_start(env, passes=1)[3]
    assert one_pass.sum() == pytest.approx(optimum / 2, abs=1e-9)
    started = episode_bound(env, replace(LP, residual_passes=3))
    assert started["residual_booked"] == pytest.approx(optimum, abs=1e-9)
    assert started["bound_completed"] == pytest.approx(optimum, abs=1e-6)
    assert len(started["rounds"]) == 1


def scarce_env(sgl_mbps: int, storage_gbit: int | None):
    """12 slots of the small scenario with 300 missions, downlinks at ``sgl_mbps``, storage (Gbit per
    satellite) as the small scenario's or ``storage_gbit``."""
    storage = (
        [] if storage_gbit is None else [f"resources.{k}_storage_gbit={storage_gbit}" for k in ("ncs", "cs")]
    )
    cfg = compose(
        [
            *SMALL,
            "time.n_slots=12",
            f"sgl.fixed_rate_mbps={sgl_mbps}",
            *storage,
            "scenario.domains.D1.missions.common_total=200",
            "scenario.domains.D2.missions.common_total=100",
        ]
    )
    env = env_from_config(cfg, plan=build_contact_plan(plan_config(cfg)), batch_size=1, seed=0)
    env.reset(seed=0)
    return env


def scarce_downlinks():
    """Downlinks at 5 Mbps, storage ample: downlink time binds."""
    return scarce_env(5, 100)


@pytest.mark.parametrize(("sgl_mbps", "storage_gbit", "full"), [(5, 100, "link"), (40, None, "storage")])
def test_residual_routes_are_routes_within_links_and_storage(sgl_mbps, storage_gbit, full):
    """Each booked route starts at its source, moves one feasible step per slot and downlinks before the
    deadline; the sources' supplies, each sender's slot (eq. Link), each satellite's storage at the slot's
    start (eq. Storage) and the env's acceptance rule (held - downlinked + received) hold what is booked on
    them, the binding one full somewhere; several passes book more than one."""
    env = scarce_env(sgl_mbps, storage_gbit)
    tables, sources, routes, flows = residual_start(env, passes=6)
    target = tables.choice_target.numpy()
    feasible, wait = tables.feasible.numpy(), tables.n_relays + 1
    volume = sources.g_volume[sources.group[routes.owner]]
    for r in range(routes.n_routes):
        k = np.nonzero(routes.route == r)[0]
        t, n, c = routes.t[k], routes.n[k], routes.c[k]
        src = routes.owner[r]
        assert t[0] == sources.g_created[sources.group[src]] and n[0] == sources.origin[src]
        assert np.array_equal(t, np.arange(t[0], t[0] + k.size))
        assert c[-1] == 0 and (c[:-1] != 0).all() and t[-1] < sources.g_deadline[sources.group[src]]
        sent = c != wait
        assert feasible[t[sent], n[sent], c[sent]].all()
        moved = np.where(c[:-1] == wait, n[:-1], target[n[:-1], c[:-1]])
        assert np.array_equal(moved, n[1:])
    assert (
        np.bincount(routes.owner, weights=flows, minlength=sources.n_sources) <= sources.count + 1e-9
    ).all()
    t_slots, n_sats = tables.feasible.shape[:2]
    gbit = (flows * volume)[routes.route]
    cell = routes.t * n_sats + routes.n
    sent = routes.c != wait
    cap = tables.rate_mbps.numpy()[routes.t, routes.n, routes.c] * tables.slot_s / 1e3
    share = np.bincount(cell[sent], weights=gbit[sent] / cap[sent], minlength=t_slots * n_sats)
    storage = np.tile(tables.storage_max.numpy(), t_slots)
    held = np.bincount(cell, weights=gbit, minlength=t_slots * n_sats)
    relay = sent & (routes.c != 0)
    received = routes.t[relay] * n_sats + target[routes.n[relay], routes.c[relay]]
    kept = np.bincount(cell[routes.c != 0], weights=gbit[routes.c != 0], minlength=t_slots * n_sats)
    after = kept + np.bincount(received, weights=gbit[relay], minlength=t_slots * n_sats)
    assert share.max() <= 1 + 1e-9 and (held <= storage + 1e-9).all() and (after <= storage + 1e-9).all()
    use = share if full == "link" else np.maximum(held, after) / storage
    assert use.max() > 0.99
    assert residual_start(env, passes=1)[3].sum() < flows.sum()


def test_a_residual_start_certifies_the_same_relaxation_in_fewer_rounds():
    env = scarce_downlinks()
    exact = episode_bound(env, ARCS)["objective"]
    cold = episode_bound(env, LP)
    started = episode_bound(env, replace(LP, residual_passes=6))
    for result in (cold, started):
        assert result["status"].startswith("Optimal, converged")
        assert exact - 1e-6 <= result["bound_completed"] <= result["objective"] + LP.gap + 1e-6
    assert all(cert >= exact - 1e-6 for _, _, cert in started["rounds"])
    assert started["rounds"][0][1] > cold["rounds"][0][1]  # the first master carries more
    assert len(started["rounds"]) < len(cold["rounds"])


def test_a_route_s_value_is_the_one_its_pricing_found(small_plan):
    """``_route_values`` prices traced routes column by column; at the pricing's own duals it must give the
    pricing program's values (the smoothed rounds rely on it to judge a route at the master's duals)."""
    from hicms.bound.paths import _route_values, price_routes, step_costs
    from hicms.bound.program import ProgramBuilder, add_coupling, mission_sources

    env = env_from_config(compose(SMALL), plan=small_plan, batch_size=1, seed=0)
    env.reset(seed=0)
    tables = env.tables
    sources = mission_sources(
        episode_missions(env.missions, 0, tables.n_slots),
        env.classes,
        tables.n_slots,
        tables.feasible.shape[1],
    )
    b = ProgramBuilder()
    b.add_rows(-np.inf, sources.count, sources.n_sources)
    cp = add_coupling(b, tables, initial_battery_j(env))
    n_rows = b.program().matrix.shape[0]
    y = np.random.default_rng(3).random(n_rows - sources.n_sources) * 1e-3
    values, choice = price_routes(
        tables, sources, step_costs(cp, tables, np.concatenate((np.zeros(sources.n_sources), y)))
    )
    found = np.nonzero(np.isfinite(values.numpy()))[0]
    assert found.size > 0
    np.testing.assert_allclose(
        _route_values(tables, cp, sources, found, choice, y), values.numpy()[found], atol=1e-9
    )


def test_window_aggregation_only_loosens(small_plan):
    env = env_from_config(compose(SMALL), plan=small_plan, batch_size=1, seed=0)
    env.reset(seed=0)
    exact = episode_bound(env, ARCS)["bound_completed"]
    loose = episode_bound(env, replace(ARCS, window_share=1.0))
    assert loose["windows"] == [18, 72] and loose["bound_completed"] >= exact - 1e-6


def test_certificate_holds_for_any_duals(small_plan):
    """The Lagrangian certificate is an upper bound for every dual vector, not only the optimal one."""
    env = env_from_config(compose(SMALL), plan=small_plan, batch_size=1, seed=0)
    env.reset(seed=0)
    tables = env.tables
    groups = group_missions(
        episode_missions(env.missions, 0, tables.n_slots),
        env.classes,
        window_slots(env.classes, 0.0),
        tables.n_slots,
        tables.feasible.shape[1],
    )
    program, _ = arc_program(tables, groups, initial_battery_j(env))
    optimum = episode_bound(env, ARCS)["objective"]
    rng = np.random.default_rng(0)
    for y in (
        np.zeros(program.matrix.shape[0]),
        rng.random(program.matrix.shape[0]),
        rng.normal(size=program.matrix.shape[0]),
    ):
        assert certified_bound(program, y) >= optimum - 1e-6


# ----------------------------------------------------------------------------------------- CGR on a real plan
def test_cgr_never_takes_a_masked_action_and_conserves_missions():
    cfg = compose(["scenario=k2", "algorithm=cgr", "env.check_actions=true"])
    env = env_from_config(cfg, batch_size=2, seed=3)
    policy = CgrPolicy(env)
    with torch.no_grad():
        td = env.rollout(env.plan.n_slots, policy, break_when_any_done=False)  # raises on a masked action
    m = td["next", "metrics"]
    assert torch.equal(m["generated"], m["completed"] + m["expired"] + m["dropped"] + m["stored"])
    assert (m["completed"][:, -1] > 0.9 * m["generated"][:, -1]).all()  # the plan leaves room: CGR uses it
    ncms = env_from_config(compose(["scenario=k2", "algorithm=ncms"]), plan=env.plan, batch_size=2, seed=3)
    with torch.no_grad():
        ref = ncms.rollout(
            ncms.plan.n_slots,
            build_agent(compose(["algorithm=ncms"]), ncms).policy,
            break_when_any_done=False,
        )
    assert (m["completed"][:, -1] > ref["next", "metrics", "completed"][:, -1]).all()


# ----------------------------------------------------------------------------------------- configuration, CLI
def test_bad_bound_options_name_the_key():
    with pytest.raises(ConfigError, match="bound.method='dual'"):
        bound_config(compose(["bound.method=dual"]))
    with pytest.raises(ConfigError, match="bound.window_share=2"):
        bound_config(compose(["bound.window_share=2"]))
    with pytest.raises(ConfigError, match=r"bound.smoothing=1.0: must lie in \[0, 1\)"):
        bound_config(compose(["bound.smoothing=1"]))
    with pytest.raises(ConfigError, match=r"bound.master='ipm': must be one of \('simplex', 'ipx'\)"):
        bound_config(compose(["bound.master=ipm"]))
    with pytest.raises(ConfigError, match=r"bound.residual_passes=-1: must be a count >= 0"):
        bound_config(compose(["bound.residual_passes=-1"]))
    with pytest.raises(ConfigError, match=r"bound.rel_gap=-0.1: must lie in \[0, 1\)"):
        bound_config(compose(["bound.rel_gap=-0.1"]))
    with pytest.raises(ConfigError, match="bound.colour: unknown key"):
        bound_config(compose(["+bound.colour=red"]))


def test_command_line_writes_the_bound(tmp_path):
    out = tmp_path / "bound.json"
    cmd = [
        sys.executable,
        "-m",
        "hicms.bound",
        *SMALL,
        "seed=0",
        f"bound.out={out}",
        "bound.ilp=true",
        f"hydra.run.dir={tmp_path}",
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    result = json.loads(out.read_text())
    for key in ("scenario", "mode", "seed", "generated", "bound_completed", "solve_s", "status"):
        assert key in result
    assert result["scenario"] == "k2" and result["mode"] == "common" and result["seed"] == 0
    assert result["bound_completed"] >= result["ilp"]["objective"] - 1e-6
