"""The LP machinery both formulations share: the bound's settings, the episode's missions as commodities and
sources, the program builder, the per-slot coupling rows (storage, transmit time, energy), the HiGHS solver and
the Lagrangian certificate (docs/bound.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import highspy
import numpy as np
import scipy.sparse as sp
import torch

from hicms.config import require
from hicms.env.routes import earliest_delivery
from hicms.env.tables import StaticTables
from hicms.missions import MissionClass
from hicms.physics.links import slot_volume_gbit

METHODS = ("paths", "arcs")
SOLVERS = ("ipx", "ipm", "simplex", "pdlp", "choose")
MASTERS = ("simplex", "ipx")
INF = highspy.kHighsInf


def as_numpy(x: torch.Tensor) -> np.ndarray:
    """A CPU numpy copy, float64 for floating tensors."""
    out = x.detach().cpu().numpy()
    return out.astype(np.float64) if x.dtype.is_floating_point else out


@dataclass
class BoundConfig:
    """The ``bound:`` section of conf/config.yaml, which holds its values and their meaning
    (``hicms.config.shipped(BoundConfig, "config.yaml", "bound")``)."""

    out: str | None
    method: str
    ilp: bool
    window_share: float
    solver: str
    master: str
    gap: float
    rel_gap: float
    smoothing: float
    link_price_steps: int
    residual_passes: int
    max_rounds: int
    time_limit_s: float
    mip_rel_gap: float
    threads: int | None
    log: bool

    def validate(self, path: str) -> None:
        require(self.method in METHODS, f"{path}.method", self.method, f"must be one of {METHODS}")
        require(
            0.0 <= self.window_share <= 1.0, f"{path}.window_share", self.window_share, "must lie in [0, 1]"
        )
        require(self.solver in SOLVERS, f"{path}.solver", self.solver, f"must be one of {SOLVERS}")
        require(self.master in MASTERS, f"{path}.master", self.master, f"must be one of {MASTERS}")
        require(self.gap >= 0, f"{path}.gap", self.gap, "must be >= 0")
        require(0 <= self.rel_gap < 1, f"{path}.rel_gap", self.rel_gap, "must lie in [0, 1)")
        require(0 <= self.smoothing < 1, f"{path}.smoothing", self.smoothing, "must lie in [0, 1)")
        require(
            self.link_price_steps >= 0,
            f"{path}.link_price_steps",
            self.link_price_steps,
            "must be a count >= 0 (0 = no warm start)",
        )
        require(
            self.residual_passes >= 0,
            f"{path}.residual_passes",
            self.residual_passes,
            "must be a count >= 0 (0 = the first routes only)",
        )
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
    return {name: as_numpy(pool[name][batch][real]) for name in ("created", "origin", "cls", "deadline")}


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
class ProgramBuilder:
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
    e_min, e_max, harvest = (
        as_numpy(tables.battery_min),
        as_numpy(tables.battery_max),
        as_numpy(tables.harvest_j),
    )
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
    spend: int  # transmit + receive energy - sigma <= 0 (kJ)
    head: int  # sigma <= headroom above E_min (or its concave envelope)
    dyn: int  # e[t + 1] <= e[t] - E_o - sigma + E_h (+ the clamp's lift); no row for the last slot

    def row(self, base: int, t: np.ndarray, n: np.ndarray) -> np.ndarray:
        return base + t * self.n_sats + n


def add_coupling(b: ProgramBuilder, tables: StaticTables, initial_j: np.ndarray) -> Coupling:
    """The per-(slot, satellite) rows every formulation shares, and the energy columns sigma and e (kJ)."""
    t_slots, n_sats = tables.feasible.shape[:2]
    tn = t_slots * n_sats
    storage = np.tile(as_numpy(tables.storage_max), t_slots)
    floor = battery_floor_j(tables, initial_j)
    e_min, e_max, nominal = as_numpy(tables.battery_min), as_numpy(tables.battery_max), tables.nominal_j
    # headroom sigma <= max(e - E_o - E_min, 0): linear where e >= E_o + E_min surely, else the chord of
    # max(., 0) between e = floor and e = E_max (its concave envelope on that interval)
    low = floor - nominal - e_min
    high = np.broadcast_to(e_max - nominal - e_min, low.shape)
    slope = np.where(low >= 0, 1.0, np.where(high > 0, high / np.maximum(high - low, 1e-12), 0.0))
    head_hi = np.where(low >= 0, -(nominal + e_min), -slope * floor) / 1e3
    # the env clamps a drained battery at 0, adding at most max(0, E_o - b) <= max(0, E_o - floor)
    lift = np.maximum(0.0, nominal - floor)
    dyn_hi = (as_numpy(tables.harvest_j) - nominal + lift)[:-1] / 1e3
    cp = Coupling(
        n_sats=n_sats,
        start=b.add_rows(-INF, storage, tn),
        accept=b.add_rows(-INF, storage, tn),
        link=b.add_rows(-INF, 1.0, tn),
        # <= rather than =: sigma only tightens the rows it enters, so a larger sigma never helps (the same
        # optimum) and the row's dual is >= 0; as an equality a slot no route uses (sigma = 0) could take any
        # negative dual, which makes routes through it look profitable and the certificate loose
        spend=b.add_rows(-INF, 0.0, tn),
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
    rate = as_numpy(tables.rate_mbps)[t, n, choice]
    capacity = slot_volume_gbit(rate, tables.slot_s)
    target = as_numpy(tables.choice_target)[n, choice]
    down, wait = choice == 0, choice == n_relays + 1
    relay = ~down & ~wait
    idx = np.arange(t.shape[0])
    safe_rate = np.where(wait, 1.0, rate)
    tx_w = np.where(down, tables.sgl_tx_w, tables.isl_tx_w)
    parts = [
        (idx, cp.row(cp.start, t, n), volume),
        (idx[~down], cp.row(cp.accept, t, n)[~down], volume[~down]),
        (idx[relay], cp.row(cp.accept, t[relay], target[relay]), volume[relay]),
        (idx[~wait], cp.row(cp.link, t, n)[~wait], volume[~wait] / capacity[~wait]),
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
    ed = as_numpy(earliest_delivery(tables, wait="always").slot)
    feasible = as_numpy(tables.feasible[:, :, 1:-1])
    target = as_numpy(tables.choice_target[:, 1:-1])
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


def certified_bound(program: Program, row_dual: np.ndarray) -> float:
    """max c x <= sum_i max_{r in [lo, hi]} y_i r + sum_j max_{x in [lo, hi]} (c - A^T y)_j x, for any y.

    Entries of y that would multiply an infinite row bound are set to 0 first; all columns have finite bounds.
    Both signs of the duals are tried (the solver's sign convention then does not matter); the smaller wins.
    """
    best = math.inf
    for y in (row_dual, -row_dual):
        y = valid_duals(y, program.row_lo, program.row_hi)
        rows = row_term(y, program.row_lo, program.row_hi)
        reduced = program.cost - program.matrix.T @ y
        best = min(best, rows + col_term(reduced, program.col_lo, program.col_hi))
    return best


def valid_duals(y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    y = np.where((y > 0) & ~np.isfinite(hi), 0.0, y)
    return np.where((y < 0) & ~np.isfinite(lo), 0.0, y)


def row_term(y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    return float(np.where(y > 0, y * np.where(y > 0, hi, 0.0), y * np.where(y < 0, lo, 0.0)).sum())


def col_term(reduced: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    return float(np.where(reduced > 0, reduced * hi, reduced * lo).sum())


def highs_solver(cfg: BoundConfig) -> highspy.Highs:
    h = highspy.Highs()
    h.setOptionValue("output_flag", cfg.log)
    h.setOptionValue("time_limit", float(cfg.time_limit_s))
    if cfg.threads is not None:
        h.setOptionValue("threads", int(cfg.threads))
    return h


def pass_program(h: highspy.Highs, program: Program) -> None:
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


def initial_battery_j(env: Any) -> np.ndarray:
    return as_numpy(env.tables.battery_max) * env.setup.resources.initial_battery_fraction
