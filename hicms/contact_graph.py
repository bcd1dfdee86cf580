"""The time-expanded contact graph of a scenario and its earliest-delivery dynamic program.

Node (t, n) is satellite n during slot t. Its out-edges are the env's choices at that slot: the downlink (to
the best visible station, ends the path), each feasible relay (an ISL or IDL to satellite m, arriving at
(t + 1, m): a mission moves at most one hop per slot) and waiting (to (t + 1, n)). CGR (hicms.algorithms.cgr)
routes on it and the upper bound (hicms.bound) prunes its arc form with it; both read the env's own
StaticTables, so the graph is exactly the one the env steps on.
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
    slot = torch.where(key >= never, t_slots, key // span)
    hops = torch.where(key >= never, 0, key % span)
    return EarliestDelivery(slot=slot, hops=hops, choice=choice, key=key, span=span)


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
