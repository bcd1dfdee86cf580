"""A proven upper bound on completed missions: an LP relaxation of the CMS problem, solved with HiGHS.

``python -m hicms.bound scenario=k3 mode=common seed=0`` draws the episode's missions exactly as the env does
for that seed (batch entry 0), builds the relaxation on the time-expanded network and prints the bound.
docs/bound.md states the program and why each relaxation only loosens it. In short, per satellite and slot:
storage at the slot's start <= B_max and the env's acceptance rule (held - downlinked + received <= B_max);
one transmit link, relaxed to sum over links of volume / capacity <= 1; energy spent <= the headroom above
E_min (its concave envelope where the battery may have fallen below E_min + E_o); battery dynamics with
harvest, the clip at E_max a free spill. Missions move on the env's own links, at most one hop per slot and
only before their deadline, and are fractional; expiry and drops are free disposal.

Two formulations of the same relaxation:
- ``paths`` (default): one supply row per (class, creation slot, origin) and one column per route, generated
  by a pricing dynamic program over the time-expanded graph (column generation). Nothing is aggregated beyond
  identical missions, so this is the exact fractional relaxation, and its master LP stays small;
- ``arcs``: arc flows per commodity, commodities grouped by (class, creation window); windows longer than a
  slot only lengthen survival (a looser bound), ``bound.window_share=0`` is exact. The exact ILP
  (``bound.ilp``: integer missions, binary link choices) uses this form with one-slot windows: tiny scenarios.

The reported bound is a Lagrangian certificate, valid for any dual vector y whatever the solver's tolerances:
the coupling rows priced by y, plus every column's (or route's, via the pricing program) best reduced profit.
"""

from __future__ import annotations

import math
import resource
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import highspy
import hydra
import numpy as np
import scipy.sparse as sp
import torch
from omegaconf import DictConfig

from hicms.atomic import write_json
from hicms.cli import hydra_task, run_entry_point
from hicms.config import ConfigError, build, require, to_container
from hicms.contact_graph import earliest_delivery, one_intra_op_thread
from hicms.env.tables import StaticTables
from hicms.missions import MissionClass

METHODS = ("paths", "arcs")
SOLVERS = ("ipx", "ipm", "simplex", "pdlp", "choose")
INF = highspy.kHighsInf


def _np(x: torch.Tensor) -> np.ndarray:
    """A CPU numpy copy, float64 for floating tensors."""
    out = x.detach().cpu().numpy()
    return out.astype(np.float64) if x.dtype.is_floating_point else out


@dataclass
class BoundConfig:
    """The ``bound:`` section of conf/config.yaml."""

    out: str | None = None
    method: str = "paths"
    ilp: bool = False
    window_share: float = 0.0
    solver: str = "ipx"
    gap: float = 0.01
    max_rounds: int = 200
    time_limit_s: float = 3600.0
    mip_rel_gap: float = 0.0
    threads: int | None = None
    log: bool = False

    def validate(self, path: str) -> None:
        require(self.method in METHODS, f"{path}.method", self.method, f"must be one of {METHODS}")
        require(
            0.0 <= self.window_share <= 1.0, f"{path}.window_share", self.window_share, "must lie in [0, 1]"
        )
        require(self.solver in SOLVERS, f"{path}.solver", self.solver, f"must be one of {SOLVERS}")
        require(self.gap >= 0, f"{path}.gap", self.gap, "must be >= 0")
        require(self.max_rounds > 0, f"{path}.max_rounds", self.max_rounds, "must be a positive count")
        require(self.time_limit_s > 0, f"{path}.time_limit_s", self.time_limit_s, "must be > 0")
        require(0 <= self.mip_rel_gap < 1, f"{path}.mip_rel_gap", self.mip_rel_gap, "must lie in [0, 1)")
        if self.threads is not None:
            require(self.threads > 0, f"{path}.threads", self.threads, "must be a positive count or null")


# --------------------------------------------------------------------------------------------- missions
def episode_missions(pool: Any, batch: int, n_slots: int) -> dict[str, np.ndarray]:
    """One batch entry's missions from the env's pool ([B, M], padded with created = T)."""
    if not 0 <= batch < pool["created"].shape[0]:
        raise ValueError(f"batch={batch}: the pool holds {pool['created'].shape[0]} batch entries")
    real = pool["created"][batch] < n_slots
    return {name: _np(pool[name][batch][real]) for name in ("created", "origin", "cls", "deadline")}


def window_slots(classes: list[MissionClass], window_share: float) -> np.ndarray:
    """Creation-window length per class: max(1, floor(share * survival)); 1 is exact."""
    return np.array([max(1, math.floor(window_share * c.survival_slots)) for c in classes], dtype=np.int64)


@dataclass
class Commodities:
    """Arc-form mission groups: class, first creation slot, latest deadline, count, supply [G, T, N]."""

    cls: np.ndarray
    volume_gbit: np.ndarray
    start: np.ndarray
    deadline: np.ndarray  # flow may move in slots < deadline
    count: np.ndarray
    supply: np.ndarray

    @property
    def n_groups(self) -> int:
        return self.cls.shape[0]


def group_missions(
    missions: dict[str, np.ndarray],
    classes: list[MissionClass],
    windows: np.ndarray,
    n_slots: int,
    n_sats: int,
) -> Commodities:
    """Group missions by (class, creation window); one-slot windows lose nothing (docs/bound.md)."""
    cls, created, origin = missions["cls"], missions["created"], missions["origin"]
    keys, group = np.unique(cls * (n_slots + 1) + created // windows[cls], return_inverse=True)
    n_groups = keys.shape[0]
    g_cls = keys // (n_slots + 1)
    start = np.full(n_groups, n_slots, dtype=np.int64)
    np.minimum.at(start, group, created)
    deadline = np.zeros(n_groups, dtype=np.int64)
    np.maximum.at(deadline, group, missions["deadline"])
    supply = np.zeros((n_groups, n_slots, n_sats), dtype=np.float64)
    np.add.at(supply, (group, created, origin), 1.0)
    volume = np.array([c.volume_gbit for c in classes], dtype=np.float64)[g_cls]
    return Commodities(
        cls=g_cls,
        volume_gbit=volume,
        start=start,
        deadline=deadline,
        count=np.bincount(group, minlength=n_groups).astype(np.float64),
        supply=supply,
    )


@dataclass
class Sources:
    """Path-form sources: identical missions, one per (class, creation slot, origin); groups (class, slot)."""

    group: np.ndarray  # [S] index into the group arrays
    origin: np.ndarray  # [S]
    count: np.ndarray  # [S]
    g_cls: np.ndarray  # [G]
    g_created: np.ndarray  # [G]
    g_deadline: np.ndarray  # [G]
    g_volume: np.ndarray  # [G]

    @property
    def n_sources(self) -> int:
        return self.group.shape[0]


def mission_sources(
    missions: dict[str, np.ndarray], classes: list[MissionClass], n_slots: int, n_sats: int
) -> Sources:
    cls, created, origin = missions["cls"], missions["created"], missions["origin"]
    keys, count = np.unique((cls * n_slots + created) * n_sats + origin, return_counts=True)
    group_key, group = np.unique(keys // n_sats, return_inverse=True)
    g_cls, g_created = group_key // n_slots, group_key % n_slots
    survival = np.array([c.survival_slots for c in classes], dtype=np.int64)
    volume = np.array([c.volume_gbit for c in classes], dtype=np.float64)
    return Sources(
        group=group,
        origin=keys % n_sats,
        count=count.astype(np.float64),
        g_cls=g_cls,
        g_created=g_created,
        g_deadline=g_created + survival[g_cls],
        g_volume=volume[g_cls],
    )


# --------------------------------------------------------------------------------------------- the program
class _Builder:
    """Collects columns, rows and COO entries block by block, then one sparse matrix."""

    def __init__(self) -> None:
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []
        self.n_cols = self.n_rows = 0
        self.col_lo: list[np.ndarray] = []
        self.col_hi: list[np.ndarray] = []
        self.cost: list[np.ndarray] = []
        self.integer: list[np.ndarray] = []
        self.row_lo: list[np.ndarray] = []
        self.row_hi: list[np.ndarray] = []
        self.blocks: dict[str, slice] = {}

    def add_cols(
        self, name: str, lo: np.ndarray, hi: np.ndarray, cost: np.ndarray | float = 0.0, integer: bool = False
    ) -> np.ndarray:
        n = lo.shape[0]
        self.blocks[name] = slice(self.n_cols, self.n_cols + n)
        ids = np.arange(self.n_cols, self.n_cols + n)
        self.n_cols += n
        self.col_lo.append(np.asarray(lo, dtype=np.float64))
        self.col_hi.append(np.asarray(hi, dtype=np.float64))
        self.cost.append(np.broadcast_to(np.asarray(cost, dtype=np.float64), (n,)))
        self.integer.append(np.full(n, integer))
        return ids

    def add_rows(self, lo: np.ndarray | float, hi: np.ndarray | float, n: int) -> int:
        first = self.n_rows
        self.n_rows += n
        self.row_lo.append(np.broadcast_to(np.asarray(lo, dtype=np.float64), (n,)))
        self.row_hi.append(np.broadcast_to(np.asarray(hi, dtype=np.float64), (n,)))
        return first

    def entries(self, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray | float) -> None:
        vals = np.broadcast_to(np.asarray(vals, dtype=np.float64), rows.shape)
        self.rows.append(rows)
        self.cols.append(cols)
        self.vals.append(vals)

    def program(self) -> Program:
        coo = (np.concatenate(self.vals), (np.concatenate(self.rows), np.concatenate(self.cols)))
        matrix = sp.csc_matrix(coo, shape=(self.n_rows, self.n_cols))
        return Program(
            cost=np.concatenate(self.cost),
            matrix=matrix,
            row_lo=np.concatenate(self.row_lo),
            row_hi=np.concatenate(self.row_hi),
            col_lo=np.concatenate(self.col_lo),
            col_hi=np.concatenate(self.col_hi),
            integer=np.concatenate(self.integer),
            blocks=self.blocks,
        )


@dataclass
class Program:
    """max cost x subject to row_lo <= matrix x <= row_hi, col_lo <= x <= col_hi."""

    cost: np.ndarray
    matrix: sp.csc_matrix
    row_lo: np.ndarray
    row_hi: np.ndarray
    col_lo: np.ndarray
    col_hi: np.ndarray
    integer: np.ndarray
    blocks: dict[str, slice] = field(default_factory=dict)


def battery_floor_j(tables: StaticTables, initial_j: np.ndarray) -> np.ndarray:
    """A lower bound [T, N] on the env's battery under any policy.

    The env spends at most max(b - E_o - E_min, 0) in a slot, so the lowest next battery is
    min(max(min(E_min, b - E_o), 0) + E_h, E_max), non-decreasing in b: iterated from the start, a bound.
    """
    e_min, e_max, harvest = _np(tables.battery_min), _np(tables.battery_max), _np(tables.harvest_j)
    floor = np.empty((tables.n_slots, initial_j.shape[0]))
    floor[0] = initial_j
    for t in range(tables.n_slots - 1):
        low = np.maximum(np.minimum(e_min, floor[t] - tables.nominal_j), 0.0)
        floor[t + 1] = np.minimum(low + harvest[t], e_max)
    return floor


@dataclass
class Coupling:
    """Base row of each per-(slot, satellite) block; row = base + t * N + n."""

    n_sats: int
    start: int  # eq. Storage at the slot's start: held <= B_max
    accept: int  # the env's acceptance: held - downlinked + received <= B_max
    link: int  # eq. Link relaxed: sum over links of volume / capacity <= 1
    spend: int  # transmit + receive energy - sigma = 0 (kJ)
    head: int  # sigma <= headroom above E_min (or its concave envelope)
    dyn: int  # e[t + 1] <= e[t] - E_o - sigma + E_h (+ the clamp's lift); no row for the last slot

    def row(self, base: int, t: np.ndarray, n: np.ndarray) -> np.ndarray:
        return base + t * self.n_sats + n


def add_coupling(b: _Builder, tables: StaticTables, initial_j: np.ndarray) -> Coupling:
    """The per-(slot, satellite) rows every formulation shares, and the energy columns sigma and e (kJ)."""
    t_slots, n_sats = tables.feasible.shape[:2]
    tn = t_slots * n_sats
    storage = np.tile(_np(tables.storage_max), t_slots)
    floor = battery_floor_j(tables, initial_j)
    e_min, e_max, nominal = _np(tables.battery_min), _np(tables.battery_max), tables.nominal_j
    # headroom sigma <= max(e - E_o - E_min, 0): linear where e >= E_o + E_min surely, else the chord of
    # max(., 0) between e = floor and e = E_max (its concave envelope on that interval)
    low = floor - nominal - e_min
    high = np.broadcast_to(e_max - nominal - e_min, low.shape)
    slope = np.where(low >= 0, 1.0, np.where(high > 0, high / np.maximum(high - low, 1e-12), 0.0))
    head_hi = np.where(low >= 0, -(nominal + e_min), -slope * floor) / 1e3
    # the env clamps a drained battery at 0, adding at most max(0, E_o - b) <= max(0, E_o - floor)
    lift = np.maximum(0.0, nominal - floor)
    dyn_hi = (_np(tables.harvest_j) - nominal + lift)[:-1] / 1e3
    cp = Coupling(
        n_sats=n_sats,
        start=b.add_rows(-INF, storage, tn),
        accept=b.add_rows(-INF, storage, tn),
        link=b.add_rows(-INF, 1.0, tn),
        spend=b.add_rows(0.0, 0.0, tn),
        head=b.add_rows(-INF, head_hi.reshape(-1), tn),
        dyn=b.add_rows(-INF, dyn_hi.reshape(-1), tn - n_sats),
    )
    all_t, all_n = np.repeat(np.arange(t_slots), n_sats), np.tile(np.arange(n_sats), t_slots)
    sigma = b.add_cols("sigma", np.zeros(tn), np.tile(e_max, t_slots) / 1e3)
    b.entries(cp.row(cp.spend, all_t, all_n), sigma, -1.0)
    b.entries(cp.row(cp.head, all_t, all_n), sigma, 1.0)
    before_last, after_first = all_t < t_slots - 1, all_t > 0
    b.entries(cp.row(cp.dyn, all_t[before_last], all_n[before_last]), sigma[before_last], 1.0)
    e_lo = np.maximum(floor.reshape(-1) / 1e3 - 1e-9, 0.0)
    e_hi = np.tile(e_max, t_slots) / 1e3
    e_lo[:n_sats] = e_hi[:n_sats] = initial_j / 1e3
    e = b.add_cols("e", e_lo, e_hi)
    b.entries(cp.row(cp.head, all_t, all_n), e, -slope.reshape(-1))
    b.entries(cp.row(cp.dyn, all_t[before_last], all_n[before_last]), e[before_last], -1.0)
    b.entries(cp.row(cp.dyn, all_t[after_first] - 1, all_n[after_first]), e[after_first], 1.0)
    return cp


def step_entries(
    cp: Coupling, tables: StaticTables, t: np.ndarray, n: np.ndarray, choice: np.ndarray, volume: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coupling-row entries of moving ``volume`` Gbit from (t, n) by choice 0 downlink, 1..L relay, L+1 wait.

    Returns (step index, row, value) triples: held at the start of t (all); held - downlinked + received at
    the sender (relay, wait) and at the receiver (relay); link use volume / capacity (downlink, relay);
    transmit energy at the sender and receive energy at the receiver (kJ). Choices must be feasible.
    """
    n_relays = tables.n_relays
    rate = _np(tables.rate_mbps)[t, n, choice]
    target = _np(tables.choice_target)[n, choice]
    down, wait = choice == 0, choice == n_relays + 1
    relay = ~down & ~wait
    idx = np.arange(t.shape[0])
    safe_rate = np.where(wait, 1.0, rate)
    tx_w = np.where(down, tables.sgl_tx_w, tables.isl_tx_w)
    parts = [
        (idx, cp.row(cp.start, t, n), volume),
        (idx[~down], cp.row(cp.accept, t, n)[~down], volume[~down]),
        (idx[relay], cp.row(cp.accept, t[relay], target[relay]), volume[relay]),
        (idx[~wait], cp.row(cp.link, t, n)[~wait], (volume / (safe_rate * tables.slot_s / 1e3))[~wait]),
        (idx[~wait], cp.row(cp.spend, t, n)[~wait], (volume * tx_w / safe_rate)[~wait]),
        (idx[relay], cp.row(cp.spend, t[relay], target[relay]), (volume * tables.rx_w / safe_rate)[relay]),
    ]
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))


# --------------------------------------------------------------------------------------------- arc form
def alive_nodes(tables: StaticTables, groups: Commodities) -> np.ndarray:
    """[G, T, N]: where a group's flow can be and still be downlinked before its deadline.

    Forward: reachable from the group's origins one hop per slot (or by waiting); backward: the relaxed
    earliest delivery (waiting allowed everywhere) is before the deadline. Flow anywhere else never reaches a
    station in time, so leaving those variables out keeps the optimum.
    """
    t_slots, n_sats = tables.feasible.shape[:2]
    ed = _np(earliest_delivery(tables, wait="always").slot)
    feasible = _np(tables.feasible[:, :, 1:-1])
    target = _np(tables.choice_target[:, 1:-1])
    alive = np.zeros((groups.n_groups, t_slots, n_sats), dtype=bool)
    reach = np.zeros((groups.n_groups, n_sats), dtype=np.float32)
    for t in range(t_slots):
        if t > 0:
            tail, j = np.nonzero(feasible[t - 1])
            adjacency = np.zeros((n_sats, n_sats), dtype=np.float32)
            adjacency[tail, target[tail, j]] = 1.0
            reach = reach + reach @ adjacency
        here = (reach > 0) | (groups.supply[:, t] > 0)
        open_ = (groups.start <= t) & (t < groups.deadline)
        here &= open_[:, None] & (ed[t][None, :] < groups.deadline[:, None])
        alive[:, t] = here
        reach = here.astype(np.float32)
    return alive


def arc_program(
    tables: StaticTables, groups: Commodities, initial_j: np.ndarray, integer: bool = False
) -> tuple[Program, np.ndarray]:
    """The arc form: flow of group g from (t, n) by choice c, conservation per alive (g, t, n).

    Returns the program and the group of each column of block "flow" (per-class results). With
    ``integer=True`` flows are integer and eq. Link is exact (binary u per feasible choice): the CMS problem.
    """
    t_slots, n_sats = tables.feasible.shape[:2]
    n_relays = tables.n_relays
    feasible = _np(tables.feasible).copy()
    feasible[:, :, -1] = True  # waiting
    target = _np(tables.choice_target)
    storage = _np(tables.storage_max)
    alive = alive_nodes(tables, groups)
    b = _Builder()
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
    link_gbit = _np(tables.rate_mbps)[ft, fn, fc] * tables.slot_s / 1e3
    capacity = np.where(fc == n_relays + 1, storage[fn], link_gbit)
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
    b: _Builder,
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
    capacity = _np(tables.rate_mbps[:, :, :-1]) * tables.slot_s / 1e3
    ut, un, uc = np.nonzero(used)
    n_sats = used.shape[1]
    u = b.add_cols("u", np.zeros(ut.shape[0]), np.ones(ut.shape[0]), integer=True)
    one = b.add_rows(-INF, 1.0, tables.n_slots * n_sats)
    b.entries(one + ut * n_sats + un, u, 1.0)
    cap_row = np.full(used.shape, -1, dtype=np.int64)
    cap_row[ut, un, uc] = b.add_rows(-INF, 0.0, ut.shape[0]) + np.arange(ut.shape[0])
    b.entries(cap_row[ut, un, uc], u, -capacity[ut, un, uc])
    b.entries(cap_row[ft[sent], fn[sent], fc[sent]], col[sent], volume[sent])


def certified_bound(program: Program, row_dual: np.ndarray) -> float:
    """max c x <= sum_i max_{r in [lo, hi]} y_i r + sum_j max_{x in [lo, hi]} (c - A^T y)_j x, for any y.

    Entries of y that would multiply an infinite row bound are set to 0 first; all columns have finite bounds.
    Both signs of the duals are tried (the solver's sign convention then does not matter); the smaller wins.
    """
    best = math.inf
    for y in (row_dual, -row_dual):
        y = _valid_duals(y, program.row_lo, program.row_hi)
        rows = _row_term(y, program.row_lo, program.row_hi)
        reduced = program.cost - program.matrix.T @ y
        best = min(best, rows + _col_term(reduced, program.col_lo, program.col_hi))
    return best


def _valid_duals(y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    y = np.where((y > 0) & ~np.isfinite(hi), 0.0, y)
    return np.where((y < 0) & ~np.isfinite(lo), 0.0, y)


def _row_term(y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    return float(np.where(y > 0, y * np.where(y > 0, hi, 0.0), y * np.where(y < 0, lo, 0.0)).sum())


def _col_term(reduced: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    return float(np.where(reduced > 0, reduced * hi, reduced * lo).sum())


def _highs(cfg: BoundConfig) -> highspy.Highs:
    h = highspy.Highs()
    h.setOptionValue("output_flag", cfg.log)
    h.setOptionValue("time_limit", float(cfg.time_limit_s))
    if cfg.threads is not None:
        h.setOptionValue("threads", int(cfg.threads))
    return h


def _pass(h: highspy.Highs, program: Program) -> None:
    """Hand the whole program to HiGHS in one call."""
    lp = highspy.HighsLp()
    lp.num_row_, lp.num_col_ = program.matrix.shape
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = program.cost, program.col_lo, program.col_hi
    lp.row_lower_, lp.row_upper_ = program.row_lo, program.row_hi
    lp.sense_ = highspy.ObjSense.kMaximize
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    m = program.matrix
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = m.indptr, m.indices, m.data
    if program.integer.any():
        lp.integrality_ = [
            highspy.HighsVarType.kInteger if i else highspy.HighsVarType.kContinuous for i in program.integer
        ]
    h.passModel(lp)


@dataclass
class Result:
    bound: float  # certified (LP) or HiGHS's dual bound (MIP)
    objective: float  # the solver's primal value: a feasible point of the relaxation (or the ILP)
    completed_by_class: list[float]
    status: str
    solve_s: float
    details: dict[str, Any]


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
    h = _highs(cfg)
    if integer:
        h.setOptionValue("mip_rel_gap", float(cfg.mip_rel_gap))
    else:
        h.setOptionValue("solver", cfg.solver)
        h.setOptionValue("run_crossover", "off")
    _pass(h, program)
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
@dataclass
class StepCosts:
    """Dual price [T, N, L + 2] of moving one Gbit from (t, n) by each choice; +inf where infeasible."""

    per_gbit: torch.Tensor


def step_costs(cp: Coupling, tables: StaticTables, y: np.ndarray) -> StepCosts:
    t_slots, n_sats, n_choice = tables.feasible.shape
    feasible = _np(tables.feasible).copy()
    feasible[:, :, -1] = True
    t, n, c = np.nonzero(feasible)
    step, rows, vals = step_entries(cp, tables, t, n, c, np.ones(t.shape[0]))
    price = np.bincount(step, weights=y[rows] * vals, minlength=t.shape[0])
    out = np.full((t_slots, n_sats, n_choice), np.inf)
    out[t, n, c] = price
    return StepCosts(torch.from_numpy(out))


def price_routes(
    tables: StaticTables, sources: Sources, costs: StepCosts
) -> tuple[torch.Tensor, torch.Tensor]:
    """The pricing program, on one intra-op thread (its ops are small: see one_intra_op_thread)."""
    with one_intra_op_thread():
        return _price_routes(tables, sources, costs)


def _price_routes(
    tables: StaticTables, sources: Sources, costs: StepCosts
) -> tuple[torch.Tensor, torch.Tensor]:
    """Best route value of each source under the dual prices: max over routes of 1 - price, -inf if none.

    A backward dynamic program per group (class, creation slot), vectorized over groups and satellites:
    V[t, n] = max(1 - price(downlink), V[t + 1, n] - price(wait), max_m V[t + 1, m] - price(relay to m)), with
    V = -inf from the group's deadline on. Returns the values [S] and the best choice [G, T, N] (int8).
    """
    t_slots, n_sats, n_choice = tables.feasible.shape
    target = tables.choice_target.cpu()
    receiver = torch.where(target >= 0, target, torch.arange(n_sats)[:, None])
    volume = torch.from_numpy(sources.g_volume)[:, None, None]
    created = torch.from_numpy(sources.g_created)
    deadline = torch.from_numpy(sources.g_deadline)
    n_groups = created.shape[0]
    choice = torch.full((n_groups, t_slots, n_sats), n_choice - 1, dtype=torch.int8)
    # value[g] holds V[t + 1] of group g; -inf once t + 1 reaches its deadline or the horizon
    value = torch.full((n_groups, n_sats), -math.inf, dtype=torch.float64)
    start_value = torch.full((n_groups, n_sats), -math.inf, dtype=torch.float64)
    for t in range(t_slots - 1, int(created.min()) - 1 if n_groups else t_slots, -1):
        live = torch.nonzero((created <= t) & (t < deadline)).squeeze(-1)  # only these groups can move at t
        nxt = torch.where((t + 1 < deadline[live])[:, None], value[live], -math.inf)
        options = nxt[:, receiver] - volume[live] * costs.per_gbit[t][None]  # [G_t, N, L + 2]
        options[:, :, 0] = 1.0 - volume[live, :, 0] * costs.per_gbit[t][None, :, 0]
        best, arg = options.max(-1)
        value[live] = best
        choice[live, t] = arg.to(torch.int8)
        starts = live[created[live] == t]
        start_value[starts] = value[starts]
    values = start_value[torch.from_numpy(sources.group), torch.from_numpy(sources.origin)]
    return values, choice


def trace_routes(
    tables: StaticTables, sources: Sources, picked: np.ndarray, choice: torch.Tensor
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The steps (route index, t, n, choice) of the best routes of the picked sources."""
    target = _np(tables.choice_target)
    best = _np(choice)
    group = sources.group[picked]
    t = sources.g_created[group].copy()
    n = sources.origin[picked].copy()
    route = np.arange(picked.shape[0])
    steps = []
    live = np.ones(route.shape[0], dtype=bool)
    while live.any():
        c = best[group[live], t[live], n[live]].astype(np.int64)
        steps.append((route[live], t[live].copy(), n[live].copy(), c))
        moved = c != 0
        idx = np.nonzero(live)[0]
        n[idx[moved]] = np.where(
            target[n[idx[moved]], c[moved]] >= 0, target[n[idx[moved]], c[moved]], n[idx[moved]]
        )
        t[idx] += 1
        live[idx[~moved]] = False
    return tuple(np.concatenate([s[i] for s in steps]) for i in range(4))


def solve_paths(
    tables: StaticTables,
    classes: list[MissionClass],
    missions: dict[str, np.ndarray],
    initial_j: np.ndarray,
    cfg: BoundConfig,
) -> Result:
    """Column generation on routes; every round prices all routes exactly, so the certificate is a bound."""
    t_slots, n_sats = tables.feasible.shape[:2]
    sources = mission_sources(missions, classes, t_slots, n_sats)
    b = _Builder()
    supply = b.add_rows(-INF, sources.count, sources.n_sources)
    cp = add_coupling(b, tables, initial_j)
    energy = b.program()  # supply and coupling rows with the energy columns only
    n_rows = energy.matrix.shape[0]
    h = _highs(cfg)
    h.setOptionValue("solver", "simplex")
    _pass(h, energy)
    route_source: list[np.ndarray] = []
    # first routes: fewest slots, then fewest hops (a tiny price per step; the bound never uses it)
    eps = np.zeros(n_rows)
    eps[cp.start : cp.start + t_slots * n_sats] = 1e-6
    eps[cp.accept : cp.accept + t_slots * n_sats] = 1e-9
    values, choice = price_routes(tables, sources, step_costs(cp, tables, eps))
    picked = np.nonzero(values.numpy() > 0.5)[0]
    # the certificate at y = 0: every mission that has a route at all
    bound, objective, status = float(sources.count[picked].sum()), 0.0, "not solved"
    history = []
    t0 = time.perf_counter()
    for round_ in range(cfg.max_rounds + 1):
        if picked.size:
            _add_routes(h, cp, tables, sources, supply, picked, choice)
            route_source.append(picked)
        h.run()
        # after new columns the last basis stays primal feasible: continue from it with the primal simplex
        h.setOptionValue("simplex_strategy", 4)
        status = h.modelStatusToString(h.getModelStatus())
        sol = h.getSolution()
        if h.getModelStatus() != highspy.HighsModelStatus.kOptimal or not sol.dual_valid:
            break
        objective = float(h.getInfo().objective_function_value)
        dual = np.asarray(sol.row_dual)
        y = _valid_duals(
            dual[supply + sources.n_sources :],
            energy.row_lo[sources.n_sources :],
            energy.row_hi[sources.n_sources :],
        )
        y_all = np.concatenate((np.zeros(sources.n_sources), y))
        values, choice = price_routes(tables, sources, step_costs(cp, tables, y_all))
        v = values.numpy()
        reduced_energy = -(energy.matrix.T @ y_all)
        certificate = (
            _row_term(y, energy.row_lo[sources.n_sources :], energy.row_hi[sources.n_sources :])
            + _col_term(reduced_energy, energy.col_lo, energy.col_hi)
            + float((sources.count * np.maximum(v, 0.0)).sum())
        )
        bound = min(bound, certificate)  # each round's certificate is a bound; so is the least of them
        history.append((round_, objective, certificate))
        if cfg.log:
            print(f"round {round_}: master {objective:.3f}, certificate {certificate:.3f}, bound {bound:.3f}")
        elapsed = time.perf_counter() - t0
        picked = np.nonzero(v - dual[supply : supply + sources.n_sources] > 1e-7)[0]
        if bound - objective <= cfg.gap or picked.size == 0 or elapsed > cfg.time_limit_s:
            break
    solve_s = time.perf_counter() - t0
    flows = np.asarray(h.getSolution().col_value)[energy.matrix.shape[1] :]
    owner = np.concatenate(route_source) if route_source else np.zeros(0, dtype=np.int64)
    by_class = np.bincount(sources.g_cls[sources.group[owner]], weights=flows, minlength=len(classes))
    converged = bound - objective <= cfg.gap or picked.size == 0
    return Result(
        bound=bound,
        objective=objective,
        completed_by_class=[float(v) for v in by_class],
        status=f"{status}, {'converged' if converged else 'stopped'} after {len(history)} rounds",
        solve_s=solve_s,
        details={
            "n_sources": sources.n_sources,
            "n_routes": int(owner.shape[0]),
            "rounds": [list(r) for r in history],
            "n_rows": n_rows,
        },
    )


def _add_routes(
    h: highspy.Highs,
    cp: Coupling,
    tables: StaticTables,
    sources: Sources,
    supply: int,
    picked: np.ndarray,
    choice: torch.Tensor,
) -> None:
    """Add the best route of each picked source as a column, all in one addCols call."""
    route, t, n, c = trace_routes(tables, sources, picked, choice)
    volume = sources.g_volume[sources.group[picked]]
    step, rows, vals = step_entries(cp, tables, t, n, c, volume[route])
    cols = np.concatenate((np.arange(picked.shape[0]), route[step]))
    rows = np.concatenate((supply + picked, rows))
    vals = np.concatenate((np.ones(picked.shape[0]), vals))
    m = sp.csc_matrix((vals, (rows, cols)), shape=(h.getNumRow(), picked.shape[0]))
    m.sum_duplicates()
    h.addCols(
        picked.shape[0],
        np.ones(picked.shape[0]),
        np.zeros(picked.shape[0]),
        sources.count[picked],
        m.nnz,
        m.indptr[:-1].astype(np.int32),
        m.indices.astype(np.int32),
        m.data,
    )


# --------------------------------------------------------------------------------------------- entry points
def initial_battery_j(env: Any) -> np.ndarray:
    return _np(env.tables.battery_max) * env.setup.resources.initial_battery_fraction


def episode_bound(env: Any, cfg: BoundConfig, batch: int = 0, integer: bool = False) -> dict[str, Any]:
    """Bound (or, with integer=True, the exact optimum) for the missions of the env's last reset."""
    tables = env.tables
    missions = episode_missions(env.missions, batch, tables.n_slots)
    initial = initial_battery_j(env)
    if integer:
        res = solve_arcs(tables, env.classes, missions, initial, cfg, integer=True)
    elif cfg.method == "paths":
        res = solve_paths(tables, env.classes, missions, initial, cfg)
    else:
        res = solve_arcs(tables, env.classes, missions, initial, cfg)
    return {
        "generated": int(missions["created"].shape[0]),
        "bound_completed": res.bound,
        # completions are whole: the floor of a bound is a bound (1e-6 absorbs rounding in the certificate)
        "bound_completed_int": int(math.floor(res.bound + 1e-6)) if math.isfinite(res.bound) else None,
        "objective": res.objective,
        "completed_by_class": res.completed_by_class,
        "status": res.status,
        "solve_s": res.solve_s,
        **res.details,
    }


def bound_config(cfg: Any) -> BoundConfig:
    data = to_container(cfg)
    if "bound" not in data:
        raise ConfigError("bound: missing section (conf/config.yaml)")
    return build(BoundConfig, data["bound"], "bound")


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
@hydra_task
def main(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig

    from hicms.env.cms_env import env_from_config
    from hicms.run_config import check_run, writable_file

    seed = check_run(cfg, "bound").root.seed
    options = bound_config(cfg)
    out = Path(options.out) if options.out else Path(HydraConfig.get().runtime.output_dir) / "bound.json"
    writable_file("bound.out", out).unlink(missing_ok=True)
    torch.set_grad_enabled(False)
    t0 = time.perf_counter()
    env = env_from_config(cfg, batch_size=1, seed=seed)
    env.reset(seed=seed)
    result: dict[str, Any] = {
        "scenario": str(cfg.scenario.name),
        "mode": str(cfg.mode.name),
        "seed": seed,
        "method": options.method,
    }
    result.update(episode_bound(env, options))
    if options.ilp:
        exact = episode_bound(env, options, integer=True)
        result["ilp"] = {k: exact[k] for k in ("bound_completed", "objective", "status", "solve_s", "n_cols")}
    result["total_s"] = time.perf_counter() - t0
    result["peak_rss_gib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    write_json(result, out)
    print(
        f"{result['scenario']} {result['mode']} seed={seed}: {result['generated']} missions generated, "
        f"upper bound on completed missions {result['bound_completed']:.3f} ({result['status']}; "
        f"{result['solve_s']:.1f} s); written to {out}"
    )
    if options.ilp:
        ilp = result["ilp"]
        print(
            f"exact ILP: optimum {ilp['objective']:.3f}, bound {ilp['bound_completed']:.3f} ({ilp['status']})"
        )


if __name__ == "__main__":
    run_entry_point(main)
