"""The time-expanded contact graph of a scenario and its earliest-delivery dynamic program.

Node (t, n) is satellite n during slot t. Its out-edges are the env's choices at that slot: the downlink (to
the best visible station, ends the path), each feasible relay (an ISL or IDL to satellite m, arriving at
(t + 1, m): a mission moves at most one hop per slot) and waiting (to (t + 1, n)). CGR (hicms.algorithms.cgr)
routes on it, the upper bound (hicms.bound) prunes its arc form with it and ``env.observation=route`` shows
its earliest deliveries; all read the env's own StaticTables, so the graph is exactly the one the env steps
on.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import torch

from hicms.env.tables import StaticTables

WAIT_MODES = ("always", "idle")


@contextmanager
def one_intra_op_thread() -> Iterator[None]:
    """Run slot-by-slot loops of small tensor ops on one thread: on a busy machine, waking a second thread per
    op costs more than the op (a 60x slower DP measured on the 2-core machine)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)


@dataclass
class EarliestDelivery:
    """For every (slot, satellite): the earliest slot at which data held there can be downlinked, and how."""

    slot: torch.Tensor  # [T + 1, N] long; T means "not within the episode" (row T is the all-T boundary)
    hops: torch.Tensor  # [T + 1, N] long, transmissions on that route including the downlink
    choice: torch.Tensor  # [T, N] long flat choice of the first step: 0 downlink, 1..L relay, L + 1 wait
    key: (
        torch.Tensor
    )  # [T + 1, N] long, (slot, hops) packed as slot * span + hops, the order routes compare by
    span: int


def earliest_delivery(tables: StaticTables, wait: str) -> EarliestDelivery:
    """Backward dynamic program over the time-expanded graph, vectorized over satellites.

    ``slot[t, n] = t`` if the downlink is feasible at (t, n), else the best over the feasible relays m of
    ``slot[t + 1, m]`` and, where waiting is allowed, ``slot[t + 1, n]``. Ties go to fewer hops, then to the
    lower choice index. ``wait="always"`` lets data wait anywhere (the relaxed graph of the upper bound);
    ``wait="idle"`` only where no link is feasible, as in the env, where hold is masked whenever a link
    exists.
    """
    if wait not in WAIT_MODES:
        raise ValueError(f"wait={wait!r}: expected one of {WAIT_MODES}")
    with one_intra_op_thread():
        return _earliest_delivery(tables, wait)


def _earliest_delivery(tables: StaticTables, wait: str) -> EarliestDelivery:
    t_slots, n_sats, n_choices = tables.feasible.shape
    span = t_slots + 2  # hops never exceed T + 1, so (slot, hops) packs into slot * span + hops
    never = t_slots * span + span - 1
    target = tables.choice_target.clamp_min(0)
    key = torch.full((t_slots + 1, n_sats), never, dtype=torch.long, device=target.device)
    choice = torch.full((t_slots, n_sats), n_choices - 1, dtype=torch.long, device=target.device)
    for t in range(t_slots - 1, -1, -1):
        key[t], choice[t] = route_step(tables.feasible[t], key[t + 1], t, target, span, wait)
    slot = delivery_slot(key, span, t_slots)
    hops = torch.where(key >= never, 0, key % span)
    return EarliestDelivery(slot=slot, hops=hops, choice=choice, key=key, span=span)


def delivery_slot(key: torch.Tensor, span: int, n_slots: int) -> torch.Tensor:
    """The slot a packed route key delivers in, ``n_slots`` where it never does."""
    never = n_slots * span + span - 1
    return torch.where(key >= never, n_slots, key // span)


def route_step(
    feasible: torch.Tensor, nxt: torch.Tensor, t: int, target: torch.Tensor, span: int, wait: str
) -> tuple[torch.Tensor, torch.Tensor]:
    """One slot of the dynamic program: each satellite's best packed (slot, hops) key and first choice at slot
    ``t`` from its feasible choices ``feasible`` [..., N, L + 2] (the hold column False) and the keys of slot
    t + 1 ``nxt`` [..., N]; any leading dims (CGR replans a batch of scenarios on their realized links)."""
    n_choices = feasible.shape[-1]
    never = (span - 2) * span + span - 1
    options = torch.full(feasible.shape, never, dtype=torch.long, device=feasible.device)
    options[..., 0] = torch.where(feasible[..., 0], t * span + 1, never)
    reached = nxt[..., target[:, 1:-1]]
    options[..., 1:-1] = torch.where(feasible[..., 1:-1] & (reached < never), reached + 1, never)
    may_wait = torch.ones_like(feasible[..., 0]) if wait == "always" else ~feasible[..., :-1].any(-1)
    options[..., -1] = torch.where(may_wait, nxt, never)
    best, arg = options.min(-1)
    if wait == "idle":
        # nothing reaches a station: any feasible link is as good as another; keep the env's rule (hold
        # only when no link is feasible) by picking the first feasible one
        first = torch.where(feasible[..., :-1].any(-1), feasible[..., :-1].long().argmax(-1), n_choices - 1)
        arg = torch.where(best >= never, first, arg)
    return best, arg


class StationAwareRoutes:
    """Each scenario's earliest-delivery route keys over the nominal plan without the contacts of the stations
    down now (as if they stayed down), planned again whenever the stations up change or a scenario starts
    again before the slot its routes were planned from (a new episode), the scenarios that need it in one
    backward pass from the earliest of their current slots: what
    ``algorithm=cgr_station`` routes on and ``env.observation=route`` shows. ISL and IDL faults stay unknown
    (the nominal plan's links), as to CGR."""

    def __init__(self, tables: StaticTables, sgl_visible: torch.Tensor, routes: EarliestDelivery):
        self.nominal = tables.feasible  # [T, N, L + 2]
        self.sgl_visible = sgl_visible  # [T, N, G]
        self.target = tables.choice_target.clamp_min(0)
        self.routes = routes
        self.n_slots = tables.n_slots
        self._planned_for: torch.Tensor | None = None  # [B, G] stations up when the routes were planned
        self._planned_from: torch.Tensor | None = None  # [B] the slot they were planned from
        self._keys: torch.Tensor | None = None  # [B, T + 1, N]

    def keys(self, t: torch.Tensor, up: torch.Tensor) -> torch.Tensor:
        """[B, T + 1, N] route keys valid from slot t [B] on, for the stations ``up`` [B, G] in slot t."""
        if self._planned_for is None or self._planned_for.shape != up.shape:
            self._planned_for = torch.zeros_like(up)
            self._planned_from = torch.full_like(t, self.n_slots)
            self._keys = self.routes.key[None].repeat(up.shape[0], 1, 1)
        changed = (up != self._planned_for).any(-1) | (t < self._planned_from)
        if not changed.any():
            return self._keys
        rows = torch.nonzero(changed).flatten()
        start = int(t[rows].min())  # the changed scenarios planned together from the earliest of their slots
        feasible = self.nominal[start:].expand(len(rows), *self.nominal[start:].shape).clone()
        feasible[..., 0] = (self.sgl_visible[start:] & up[rows, None, None, :]).any(-1)
        keys = self._keys[rows]
        with one_intra_op_thread():
            for s in range(self.n_slots - 1, start - 1, -1):
                keys[:, s], _ = route_step(
                    feasible[:, s - start], keys[:, s + 1], s, self.target, self.routes.span, "idle"
                )
        self._keys[rows] = keys
        self._planned_for[rows] = up[rows]
        self._planned_from[rows] = start
        return self._keys

    def first_step(
        self, feasible: torch.Tensor, t: torch.Tensor, up: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Each satellite's packed route key and first choice [B, N] from the links ``feasible`` [B, N, L + 2]
        up in slot t [B], towards the routes of slot t + 1: without the stations down now where ``up`` [B, G]
        is given, the nominal routes where it is None (CGR replanning as ION does)."""
        if up is None:
            nxt = self.routes.key[t + 1]
        else:
            rows = torch.arange(t.shape[0], device=t.device)
            nxt = self.keys(t, up)[rows, t + 1]
        return route_step(feasible, nxt, t[:, None], self.target, self.routes.span, "idle")
