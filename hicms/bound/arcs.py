"""The arc formulation: arc flows per commodity on the time-expanded network (and the exact ILP on tiny
scenarios)."""

from __future__ import annotations

import math
import time

import numpy as np

from hicms.bound.program import (
    INF,
    BoundConfig,
    Commodities,
    Program,
    ProgramBuilder,
    Result,
    add_coupling,
    alive_nodes,
    as_numpy,
    certified_bound,
    group_missions,
    highs_solver,
    pass_program,
    step_entries,
    window_slots,
)
from hicms.env.tables import StaticTables
from hicms.missions import MissionClass
from hicms.physics.links import slot_volume_gbit


def arc_program(
    tables: StaticTables, groups: Commodities, initial_j: np.ndarray, integer: bool = False
) -> tuple[Program, np.ndarray]:
    """The arc form: flow of group g from (t, n) by choice c, conservation per alive (g, t, n).

    Returns the program and the group of each column of block "flow" (per-class results). With
    ``integer=True`` flows are integer and eq. Link is exact (binary u per feasible choice): the CMS problem.
    """
    t_slots, n_sats = tables.feasible.shape[:2]
    n_relays = tables.n_relays
    feasible = as_numpy(tables.feasible).copy()
    feasible[:, :, -1] = True  # waiting
    target = as_numpy(tables.choice_target)
    storage = as_numpy(tables.storage_max)
    alive = alive_nodes(tables, groups)
    b = ProgramBuilder()
    g_idx, t_idx, n_idx = np.nonzero(alive)
    node = np.full(alive.shape, -1, dtype=np.int64)
    first = b.add_rows(-INF, groups.supply[g_idx, t_idx, n_idx], g_idx.shape[0])
    node[alive] = first + np.arange(g_idx.shape[0])
    cp = add_coupling(b, tables, initial_j)
    # flow columns (g, t, n, c): (g, t, n) alive, c feasible and, unless a downlink, (g, t + 1, target) alive
    empty = np.zeros(0, dtype=np.int64)
    fg, ft, fn, fc = [empty], [empty], [empty], [empty]
    next_alive = np.concatenate((alive[:, 1:], np.zeros_like(alive[:, :1])), 1)
    receiver = np.where(target >= 0, target, np.arange(n_sats)[:, None])  # wait: the satellite itself
    for g in range(groups.n_groups):
        ok = alive[g][:, :, None] & feasible
        ok[:, :, 1:] &= next_alive[g][:, receiver[:, 1:]]
        t_g, n_g, c_g = np.nonzero(ok)
        fg.append(np.full(t_g.shape[0], g))
        ft.append(t_g)
        fn.append(n_g)
        fc.append(c_g)
    fg, ft, fn, fc = (np.concatenate(a) for a in (fg, ft, fn, fc))
    volume = groups.volume_gbit[fg]
    down = fc == 0
    capacity = np.where(
        fc == n_relays + 1,
        storage[fn],
        slot_volume_gbit(as_numpy(tables.rate_mbps)[ft, fn, fc], tables.slot_s),
    )
    fits = capacity / volume
    hi = np.minimum(groups.count[fg], np.floor(fits + 1e-9) if integer else fits)
    col = b.add_cols("flow", np.zeros(fg.shape[0]), hi, cost=down.astype(np.float64), integer=integer)
    b.entries(node[fg, ft, fn], col, 1.0)
    moved = ~down
    b.entries(node[fg[moved], ft[moved] + 1, receiver[fn[moved], fc[moved]]], col[moved], -1.0)
    step, rows, vals = step_entries(cp, tables, ft, fn, fc, volume)
    b.entries(rows, col[step], vals)
    if integer:
        _exact_link(b, tables, ft, fn, fc, col, volume)
    return b.program(), fg


def _exact_link(
    b: ProgramBuilder,
    tables: StaticTables,
    ft: np.ndarray,
    fn: np.ndarray,
    fc: np.ndarray,
    col: np.ndarray,
    volume: np.ndarray,
) -> None:
    """eq. Link exactly: binary u per (slot, satellite, choice), sum u <= 1, volume <= capacity * u.

    Only choices some flow column can use get a u: the others carry nothing whatever u is."""
    used = np.zeros(tables.feasible[:, :, :-1].shape, dtype=bool)
    sent = fc <= tables.n_relays
    used[ft[sent], fn[sent], fc[sent]] = True
    capacity = slot_volume_gbit(as_numpy(tables.rate_mbps[:, :, :-1]), tables.slot_s)
    ut, un, uc = np.nonzero(used)
    n_sats = used.shape[1]
    u = b.add_cols("u", np.zeros(ut.shape[0]), np.ones(ut.shape[0]), integer=True)
    one = b.add_rows(-INF, 1.0, tables.n_slots * n_sats)
    b.entries(one + ut * n_sats + un, u, 1.0)
    cap_row = np.full(used.shape, -1, dtype=np.int64)
    cap_row[ut, un, uc] = b.add_rows(-INF, 0.0, ut.shape[0]) + np.arange(ut.shape[0])
    b.entries(cap_row[ut, un, uc], u, -capacity[ut, un, uc])
    b.entries(cap_row[ft[sent], fn[sent], fc[sent]], col[sent], volume[sent])


def solve_arcs(
    tables: StaticTables,
    classes: list[MissionClass],
    missions: dict[str, np.ndarray],
    initial_j: np.ndarray,
    cfg: BoundConfig,
    integer: bool = False,
) -> Result:
    """The arc form, as an LP (certified) or, with integer=True, the exact ILP (one-slot windows)."""
    t_slots, n_sats = tables.feasible.shape[:2]
    windows = np.ones(len(classes), dtype=np.int64) if integer else window_slots(classes, cfg.window_share)
    groups = group_missions(missions, classes, windows, t_slots, n_sats)
    program, flow_group = arc_program(tables, groups, initial_j, integer=integer)
    h = highs_solver(cfg)
    if integer:
        h.setOptionValue("mip_rel_gap", float(cfg.mip_rel_gap))
    else:
        h.setOptionValue("solver", cfg.solver)
        h.setOptionValue("run_crossover", "off")
    pass_program(h, program)
    t0 = time.perf_counter()
    h.run()
    solve_s = time.perf_counter() - t0
    info, sol = h.getInfo(), h.getSolution()
    if integer:
        bound = float(info.mip_dual_bound)
    else:
        bound = certified_bound(program, np.asarray(sol.row_dual)) if sol.dual_valid else math.inf
    flows = program.blocks["flow"]
    flow = np.asarray(sol.col_value)[flows] if sol.value_valid else np.zeros(flow_group.shape)
    down = flow * program.cost[flows]
    by_class = np.bincount(groups.cls[flow_group], weights=down, minlength=len(classes))
    return Result(
        bound=bound,
        objective=float(info.objective_function_value),
        completed_by_class=[float(v) for v in by_class],
        status=h.modelStatusToString(h.getModelStatus()),
        solve_s=solve_s,
        details={
            "windows": windows.tolist(),
            "n_groups": groups.n_groups,
            "n_cols": program.matrix.shape[1],
            "n_rows": program.matrix.shape[0],
            "n_nonzeros": int(program.matrix.nnz),
        },
    )


# --------------------------------------------------------------------------------------------- path form
