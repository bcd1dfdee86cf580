"""Admission kernels: "in serving order while it fits" over a batch of mission buffers, with no Python loop
over satellites or missions (hicms.env.dynamics applies them to a slot's senders and relays).

A rule "take entries in serving order while the budget lasts" is a sort by (group, serving key) followed by a
segmented cumulative sum over the groups whose entries do not fit whole. The sums are integers (bits,
nanojoules): exact, so batched runs equal one-by-one runs and a mission that exactly fills a budget fits.
``docs/performance.md`` says what each of these choices buys.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import torch


def segmented_cumsum(values: torch.Tensor, groups: torch.Tensor, n_groups: int) -> torch.Tensor:
    """Inclusive cumulative sum along dim 1 restarting where the (sorted, non-decreasing) group changes;
    groups lie in [0, n_groups). A segment starts at the count of smaller groups in its row (a scatter and a
    gather: a cummax over start flags is ~10x slower on CPU)."""
    counts = torch.zeros(groups.shape[0], n_groups, dtype=torch.long, device=groups.device)
    counts.scatter_add_(1, groups, torch.ones_like(groups))
    start = (counts.cumsum(1) - counts).gather(1, groups)
    total = values.cumsum(1)
    return total - (total - values).gather(1, start)


def at_entries(x: torch.Tensor, row: torch.Tensor, col: torch.Tensor) -> torch.Tensor:
    """``x[row, col]`` for a 2-D ``x`` with contiguous rows, e.g. a state buffer narrowed to its used columns:
    one index_select over its storage (advanced indexing, and ``take`` on a strided view, are several times
    slower on CPU)."""
    if x.stride(1) != 1:
        return x[row, col]
    span = (x.shape[0] - 1) * x.stride(0) + x.shape[1] if x.numel() else 0
    return x.as_strided((span,), (1,)).index_select(0, row * x.stride(0) + col)


UNITS = 1e9  # admission sums in integer units: bits per Gbit, nanojoules per joule


def sort_order(keys: torch.Tensor, key_bound: int) -> torch.Tensor:
    """The permutation that sorts 1-D ``keys`` (unique, in [0, key_bound)) ascending.

    On CPU, numpy's vectorized sort of the keys alone is about twice as fast as ``torch.sort``, which also
    tracks indices; each entry's position rides in the low bits of its key and comes back from the sorted
    values (docs/performance.md). Elsewhere, and where the packed key would not fit 63 bits, ``torch.sort``.
    """
    keys = keys.long()
    shift = max((keys.numel() - 1).bit_length(), 1)
    if keys.device.type != "cpu" or (key_bound - 1).bit_length() + shift > 63:
        # int32 keys sort faster where they fit (CUDA's radix sort)
        narrow = keys.int() if key_bound <= 2**31 else keys
        return torch.sort(narrow, stable=True).indices
    positions = torch.arange(keys.numel(), dtype=torch.long)
    packed = (keys << shift) | positions
    return torch.from_numpy(np.sort(packed.numpy())) & ((1 << shift) - 1)


@dataclasses.dataclass
class Cost:
    """A per-entry cost [B, W] (Gbit or J) for ``in_order_within``: ``value``, times ``table.gather(1, index)``
    when a per-satellite rate table [B, N + 1] applies; or ``value`` with ``units``, the same cost in integer
    units stored with the entry, so the step need not round it. Looked up at the tight entries only, or along
    whole sorted rows of whole queues (``queues_within``)."""

    value: torch.Tensor
    units: torch.Tensor | None = None
    table: torch.Tensor | None = None
    index: torch.Tensor | None = None

    def __post_init__(self) -> None:
        if self.units is not None and self.table is not None:
            raise ValueError("Cost: units are those of value itself; they cannot be given with a rate table")
        if (self.table is None) != (self.index is None):
            raise ValueError("Cost: a rate table needs the index of each entry's row in it, and only then")


def in_order_within(
    part: torch.Tensor,
    group: torch.Tensor,
    key: torch.Tensor,
    costs: list[Cost],
    limit: list[torch.Tensor],
    totals: list[torch.Tensor],
    n_sats: int,
    key_span: int,
    unfit_by: torch.Tensor | None = None,
) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """Which entries fit, in serving order within each group, under every per-group budget.

    Only entries where ``part`` [B, W] is True take part; ``group`` [B, W] is a satellite index (< N where
    ``part``, N allowed elsewhere); ``key`` [B, W] each entry's serving rank (unique within a scenario,
    < ``key_span``); ``costs`` the entries' costs (float64, see ``Cost``), ``limit`` the matching [B, N]
    budgets and ``totals`` each cost's [B, N] sum over the participants (the caller has them from
    per-satellite quantities, which saves a scatter over the buffer). Any of these may be views of wider
    buffers (e.g. the used columns). Returns the bool [B, W] mask (a prefix of each group's serving order)
    and, per cost, the [B, N] sum over the entries that fit; with ``unfit_by`` ([B, W] satellite indices, e.g.
    each entry's sender), one more: the first cost summed over the participants that do not fit, by that
    index (only tight entries can fail, so this needs no pass over the buffer). Totals and budgets are finite
    (masks are applied as products).

    A group whose totals fit every budget takes all its entries; only the others ("tight" groups) are
    gathered into one flat list sorted by (scenario, group, rank), and per segment the running total before
    its first entry comes from a small per-segment table. The running sums are integers (cost x 1e9,
    rounded: whole bits of a Gbit, whole nanojoules of a joule) compared with the floored budget, so they are
    exact: no summation order, and so no batch composition, can change a decision, and a mission that
    exactly fills a budget fits. The float sums add the fitting entries in serving order.
    """
    batch, width = group.shape
    device = group.device
    over = torch.zeros(batch, n_sats + 1, dtype=torch.bool, device=device)
    for total, budget in zip(totals, limit, strict=True):
        over[:, :n_sats] |= total > budget
    tight = over.gather(1, group) & part
    fits = part ^ tight
    sums = [total * ~over[:, :n_sats] for total in totals]  # a product: torch.where is slow on CPU
    row, col = tight.nonzero(as_tuple=True)
    if row.numel() == 0:
        if unfit_by is not None:
            sums.append(torch.zeros_like(sums[0]))
        return fits, sums
    segs = n_sats + 1
    segments = batch * segs
    segment = row * segs + at_entries(group, row, col)
    order = sort_order(segment * key_span + at_entries(key, row, col), segments * key_span)
    row, col, segment = (x.index_select(0, order) for x in (row, col, segment))
    per_segment = torch.bincount(segment, minlength=segments)
    first = (per_segment.cumsum(0) - per_segment).clamp(max=row.numel() - 1)
    ok = torch.ones_like(row, dtype=torch.bool)
    picked = []
    for cost, budget in zip(costs, limit, strict=True):
        value = at_entries(cost.value, row, col)
        if cost.table is not None:
            value = value * at_entries(cost.table, row, at_entries(cost.index, row, col))
        units = (value * UNITS).round().long() if cost.units is None else at_entries(cost.units, row, col)
        running = units.cumsum(0)
        floored = torch.cat(
            ((budget * UNITS).floor().long(), torch.zeros_like(budget[:, :1], dtype=torch.long)), 1
        )
        threshold = floored.view(-1) + running.index_select(0, first) - units.index_select(0, first)
        ok &= running <= threshold.index_select(0, segment)
        picked.append(value)
    fits.view(-1).index_put_((row * width + col,), ok)  # tight entries are False in ``fits`` so far
    for total, value in zip(sums, picked, strict=True):
        fitted = torch.zeros(segments, dtype=total.dtype, device=device).index_add_(0, segment, value * ok)
        total += fitted.view(batch, segs)[:, :n_sats]
    if unfit_by is not None:
        unfit = torch.zeros(segments, dtype=picked[0].dtype, device=device)
        unfit.index_add_(0, row * segs + at_entries(unfit_by, row, col), picked[0] * ~ok)
        sums.append(unfit.view(batch, segs)[:, :n_sats])
    return fits, sums


ROW_SORT_SHARE = 0.5  # tight share of the buffer above which whole queues are sorted (docs/performance.md)


def _queue_key_bits(n_sats: int, key_span: int, width: int) -> tuple[int, int, int]:
    """Bits of ``queues_within``'s packed key: column, rank, and in all with the holder (up to N)."""
    col_bits, key_bits = max((width - 1).bit_length(), 1), max((key_span - 1).bit_length(), 1)
    return col_bits, key_bits, n_sats.bit_length() + key_bits + col_bits


QUEUE_BIG = 1 << 62  # a budget no queue reaches: sums of whole bits over one row stay far below 2**62


def queues_within(
    holder: torch.Tensor,
    key: torch.Tensor,
    cost: Cost,
    limit: torch.Tensor,
    active: torch.Tensor,
    counts: torch.Tensor,
    totals: torch.Tensor,
    n_sats: int,
    key_span: int,
) -> tuple[torch.Tensor, torch.Tensor]:
    """``in_order_within`` for whole queues: every active satellite offers all the entries it holds, in
    serving order while its budget lasts. ``holder`` [B, W] (N on free entries), ``key`` their ranks,
    ``cost`` with integer ``units``, ``limit`` [B, N] budgets (in ``cost.value``'s unit), ``active`` [B, N]
    bool, ``counts`` [B, N] how many entries each satellite holds and ``totals`` [B, N] their summed cost
    (the state keeps both per satellite). Returns the bool [B, W] mask and the [B, N] cost sent: the same
    as ``in_order_within`` with ``part = active[holder]``, which it runs where little of the buffer is tight
    (or the packed key would not fit 63 bits); on CPU bit for bit, float sums included (on CUDA the atomic
    float sums of either have no fixed order; the decisions are exact on both).

    Knowing each queue's length saves most of the general case's passes over the buffer: each row is
    sorted by (holder, rank, column) packed in one integer, with no tight mask; the sorted values give back
    each entry's column and holder, each queue starts at the count of the entries before it, and a running
    sum along the row minus the sum before the queue's start is the queue's running total."""
    over = (totals > limit) & active
    batch, width = holder.shape
    col_bits, key_bits, bits = _queue_key_bits(n_sats, key_span, width)
    if int((counts * over).sum()) <= ROW_SORT_SHARE * holder.numel() or bits > 63:
        part = torch.cat((active, torch.zeros_like(active[:, :1])), 1).gather(1, holder)
        sent, (sent_cost,) = in_order_within(
            part, holder, key, [cost], [limit], [totals * active], n_sats, key_span
        )
        return sent, sent_cost
    device = holder.device
    shift = col_bits + key_bits
    packed = torch.add((key << col_bits) | torch.arange(width, device=device), holder, alpha=1 << shift)
    if (
        device.type == "cpu"
    ):  # numpy sorts values alone, about twice as fast as torch.sort (docs/performance.md)
        packed = torch.from_numpy(np.sort(packed.numpy(), axis=1))
    else:
        packed = torch.sort(packed, dim=1).values
    order = packed & ((1 << col_bits) - 1)
    sorted_holder = packed >> shift
    running = cost.units.gather(1, order).cumsum(1)
    start = counts.cumsum(1) - counts  # each queue's first position in the sorted row; free entries last
    before = running.gather(1, (start - 1).clamp_min(0)) * (start > 0)
    # a queue that fits whole takes everything, an inactive one nothing (costs are >= 0), free entries nothing
    budget = torch.where(over, (limit * UNITS).floor().long(), torch.where(active, QUEUE_BIG, -1))
    threshold = torch.cat((before + budget, torch.full_like(before[:, :1], -1)), 1)
    within = running <= threshold.gather(1, sorted_holder)
    sent = torch.zeros_like(holder, dtype=torch.bool).scatter_(1, order, within)
    # the float sum of what a tight queue sends, added in serving order as in ``in_order_within``
    value = cost.value.gather(1, order) * within
    fitted = torch.zeros(batch, n_sats + 1, dtype=value.dtype, device=device).scatter_add_(
        1, sorted_holder, value
    )
    return sent, torch.where(over, fitted[:, :n_sats], totals * active)
