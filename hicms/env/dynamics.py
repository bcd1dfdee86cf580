"""One slot of the CMS dynamics (docs/model.md, "One slot"), vectorized over a batch of scenarios and all
missions.

Stored missions live in a fixed-width buffer per scenario ([B, W], ``holder`` = N marks a free entry, so the
holder is itself the scatter index of every per-satellite sum, N collecting what belongs to no satellite). Every
per-satellite quantity is a scatter over that buffer, and every "in serving order while it fits" rule is one of
``hicms.env.admission``'s kernels, so no Python loop touches a satellite or a mission.

Rules fixed here (docs/model.md explains them):
- a sender sends its queue strictly in serving order and stops at the first mission that does not fit the
  remaining link capacity or energy: no smaller mission behind it is skipped forward;
- a relay accepts offered missions (from all its senders, in serving order) while its storage and receive energy
  allow; its free storage counts its own downlink of this slot, the only outflow certain before acceptance;
- the sender spends transmit energy on everything it sent, the relay receive energy on what it accepted;
- a mission moves at most one hop per slot (missions received this slot are not sent on in it).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict

from hicms.env.admission import UNITS, Cost, at_entries, in_order_within, queues_within, segmented_cumsum
from hicms.env.tables import LinkTables, StaticTables, at_slot
from hicms.physics.links import slot_volume_gbit

FREE_DEADLINE = (
    1 << 40
)  # a free entry's deadline: no slot reaches it, so the expiry test needs no holder test
# (and 2**40 times any buffer width below 2**22 still fits the scatter of deadline sums into the free column)


def new_state(
    batch: int, n_sats: int, width: int, device: torch.device, credit_slots: bool = False
) -> TensorDict:
    """Empty buffers; ``width`` W + 1 entries, the last one a scratch slot that always stays free.
    ``deadline`` is ``FREE_DEADLINE`` on free entries (so expiry needs no holder test); ``volume`` (Gbit,
    float64) duplicates ``class_volume[cls]`` so the step need not look it up, in the precision of the
    per-satellite sums, and ``units`` the same volume in whole bits for the exact admission sums (both left
    as they are on free entries, which never take part and whose sums land in the discarded column N);
    ``stored_gbit``, ``stored_count`` and ``deadline_sum`` [B, N] are each satellite's stored volume, mission
    count and sum of deadlines, kept current by the step and by collection so that neither collection nor
    the observation rescans the buffer. ``credit_slots`` adds ``credit_slot`` (``store_forward_credit``),
    -1 (no credit) on new missions."""
    long = dict(dtype=torch.long, device=device)
    extra = {"credit_slot": torch.full((batch, width + 1), -1, **long)} if credit_slots else {}
    return TensorDict(
        {
            "t": torch.zeros(batch, **long),
            "battery_j": torch.zeros(batch, n_sats, dtype=torch.float64, device=device),
            "holder": torch.full((batch, width + 1), n_sats, **long),
            "origin": torch.zeros(batch, width + 1, **long),
            "cls": torch.zeros(batch, width + 1, **long),
            "deadline": torch.full((batch, width + 1), FREE_DEADLINE, **long),
            "key": torch.zeros(batch, width + 1, **long),
            "volume": torch.zeros(batch, width + 1, dtype=torch.float64, device=device),
            "units": torch.zeros(batch, width + 1, **long),
            "stored_gbit": torch.zeros(batch, n_sats, dtype=torch.float64, device=device),
            "stored_count": torch.zeros(batch, n_sats, **long),
            "deadline_sum": torch.zeros(batch, n_sats, **long),
            **extra,
        },
        batch_size=[batch],
        device=device,
    )


# the per-entry buffers (``credit_slot`` only where ``new_state`` made it)
BUFFERS = ("holder", "origin", "cls", "deadline", "key", "volume", "units", "credit_slot")


def used_width(holder: torch.Tensor, n_sats: int) -> int:
    """One past the last buffer column that holds a mission in any scenario (at least 1): every column from
    there on is free, so the step's buffer-wide ops need not look at it. Collection fills the lowest free
    columns and keeps the bound from here (it only grows until the next reset rescans), so it stays at the
    highest column an episode has needed, below the buffer's worst-case width."""
    live = (holder[:, :-1] < n_sats).any(0).nonzero()
    return int(live[-1]) + 1 if live.numel() else 1


def occupancy(state: TensorDict, n_sats: int, used: int) -> None:
    """Per-satellite stored volume (eq. Storage's B^t, float64), mission count and deadline sum (exact
    integers), from the buffer's first ``used`` columns: one scatter each."""
    index = state["holder"][:, :used]
    batch, width = index.shape
    zeros = dict(device=index.device)
    one = torch.ones(batch, width, dtype=torch.long, **zeros)  # an expanded source makes scatter_add slow
    for name, values, dtype in (
        ("stored_gbit", state["volume"][:, :used], torch.float64),
        ("stored_count", one, torch.long),
        ("deadline_sum", state["deadline"][:, :used], torch.long),
    ):
        out = torch.zeros(batch, n_sats + 1, dtype=dtype, **zeros).scatter_add_(1, index, values)
        state[name] = out[:, :n_sats]


def arrival_table(pool: TensorDict, slot_ptr: torch.Tensor, max_new: int, tables: StaticTables) -> TensorDict:
    """Each scenario's arrivals per slot, padded to ``max_new`` [B, T, max_new], with everything about them
    that does not depend on the state precomputed once per episode: their fields (origin, class, deadline,
    key; long, [B, T, 4, max_new], so that a slot's field is contiguous within each scenario: 32 bytes per
    padded arrival, ~50 MB at K = 3, B = 64), volume, the running volume per origin in serving order, and the
    per-domain counts."""
    batch, t_slots = slot_ptr.shape[0], tables.n_slots
    device = slot_ptr.device
    start = slot_ptr[:, :-1]  # [B, T]
    count = slot_ptr[:, 1:] - start
    offsets = torch.arange(max_new, device=device)
    valid = offsets < count[..., None]  # [B, T, max_new]
    idx = (start[..., None] + offsets).clamp(max=pool["origin"].shape[1] - 1).view(batch, -1)
    fields = [
        pool[name].gather(1, idx).view(batch, t_slots, max_new)
        for name in ("origin", "cls", "deadline", "key")
    ]
    origin, cls = fields[0], fields[1]
    volume = torch.where(valid, tables.class_volume[cls], 0.0)
    n = tables.storage_max.shape[0]
    # the pool is sorted by (slot, origin, serving key): one slot's arrivals are already in serving order
    group = torch.where(valid, origin, n).view(batch * t_slots, max_new)
    cum_volume = segmented_cumsum(volume.view(batch * t_slots, max_new), group, n + 1).view_as(volume)
    k = tables.domain_is_cm.shape[0]
    domain = torch.where(valid, tables.sat_domain[origin], k).view(batch * t_slots, max_new)
    by_domain = torch.zeros(batch * t_slots, k + 1, dtype=torch.long, device=device)
    by_domain.scatter_add_(1, domain, torch.ones_like(domain))
    return TensorDict(
        {
            "fields": torch.stack(fields, 2),
            "volume": volume,
            "cum_volume": cum_volume,
            "count": count,
            "units": (volume.double() * UNITS).round().long(),
            "by_domain": by_domain[:, :k].view(batch, t_slots, k),
        },
        batch_size=[batch, t_slots],
        device=device,
    )


def collect(
    state: TensorDict,
    arrivals: TensorDict,
    tables: StaticTables,
    counters: TensorDict,
    rows: torch.Tensor | None = None,
    used: int | None = None,
) -> int:
    """Collect the missions created at each scenario's current slot (only in ``rows`` if given, e.g. the
    entries of a partial reset); those that do not fit their origin's free storage are dropped. ``used``:
    every buffer column from there on is known to be free (None: unknown). Returns the same bound after
    collection, for the next step."""
    n = tables.storage_max.shape[0]
    t = state["t"]
    batch = t.shape[0]
    active = t < tables.n_slots
    if rows is not None:
        active = active & rows
    slot = t.clamp(max=tables.n_slots - 1)
    if bool((slot == slot[0]).all()):  # scenarios in step (the usual case): a view of one slot's column
        now = {name: value[:, int(slot[0])] for name, value in arrivals.items()}
    else:
        rows_index = torch.arange(batch, device=t.device)
        now = {name: value[rows_index, slot] for name, value in arrivals.items()}
    count = now["count"] * active
    # only as many arrival columns as this slot's busiest scenario has (views of the padded table)
    arriving = max(int(count.max()), 1)
    now.update({name: now[name][..., :arriving] for name in ("fields", "volume", "cum_volume", "units")})
    origin, cls, deadline, key = now["fields"].unbind(1)
    volume = now["volume"]
    valid = torch.arange(arriving, device=t.device) < count[:, None]
    free = tables.storage_max - state["stored_gbit"]
    accept = (now["cum_volume"] <= free.gather(1, origin)) & valid

    holder = state["holder"]
    width = holder.shape[1] - 1
    # the j-th lowest free column for j < ``arriving``: each free column scattered to its rank (from 1) among
    # the free columns, taken columns to 0; the scratch column stands in when a row has fewer. Columns from
    # ``used`` on are free, so the first ``used + arriving`` columns hold every column wanted
    scan = width if used is None else min(width, used + arriving)
    is_free = holder[:, :scan] == n
    free_rank = is_free.cumsum(1).mul_(is_free)
    columns = torch.arange(scan, device=t.device).expand(batch, -1)
    free_pos = torch.full((batch, max(scan, arriving) + 1), width, dtype=torch.long, device=t.device)
    free_pos = free_pos.scatter_(1, free_rank, columns)[:, 1 : arriving + 1]
    rank = (accept.cumsum(1) - 1).clamp(0, arriving - 1)
    pos = torch.where(accept, free_pos.gather(1, rank), width)
    volume64 = volume.double()
    for name, value in (
        ("origin", origin),
        ("cls", cls),
        ("deadline", deadline),
        ("key", key),
        ("volume", volume64),
        ("units", now["units"]),
    ):
        state[name].scatter_(1, pos, value)
    if "credit_slot" in state.keys():
        state["credit_slot"].scatter_(1, pos, torch.full_like(pos, -1))
    into = torch.where(accept, origin, n)  # the new holder, and the satellite the arrival adds to
    holder.scatter_(1, pos, into)
    holder[:, width] = n
    for name, values in (
        ("stored_gbit", volume64),
        ("stored_count", accept.long()),
        ("deadline_sum", deadline),
    ):
        added = torch.zeros(batch, n + 1, dtype=values.dtype, device=t.device).scatter_add_(1, into, values)
        state[name] = state[name] + added[:, :n]
    n_accepted = accept.sum(1)
    counters["generated_by_origin"] += torch.where(active[:, None], now["by_domain"], 0)
    counters["generated"] += count
    counters["dropped"] += count - n_accepted
    if rows is None:
        counters["slot_generated"], counters["slot_dropped"] = count, count - n_accepted
    else:
        counters["slot_generated"] = torch.where(rows, count, counters["slot_generated"])
        counters["slot_dropped"] = torch.where(rows, count - n_accepted, counters["slot_dropped"])
    if used is None:
        return used_width(holder, n)
    return max(used, int(torch.where(accept, pos, -1).max()) + 1)


@dataclass
class SlotLinks:
    """This slot's rows [B, ...] of the link tables the step reads, the plan's ([T, ...]) or each scenario's
    own ([B, T, ...])."""

    table: torch.Tensor  # the whole rate table, flat-indexed by ``rate_of``
    offset: torch.Tensor  # [B] first entry of each scenario's slot in it
    best_station: torch.Tensor  # [B, N]
    best_elevation: torch.Tensor  # [B, N]
    has_sgl: torch.Tensor  # [B, N] bool

    @staticmethod
    def of(links: StaticTables | LinkTables, t: torch.Tensor, per_scenario: bool) -> SlotLinks:
        slots, per_slot = links.rate_mbps.shape[-3], links.rate_mbps.shape[-2] * links.rate_mbps.shape[-1]
        first = t * per_slot
        if per_scenario:
            first = first + torch.arange(t.shape[0], device=t.device) * (slots * per_slot)
        return SlotLinks(
            links.rate_mbps,
            first,
            at_slot(links.best_station, t, per_scenario),
            at_slot(links.best_elevation, t, per_scenario),
            at_slot(links.feasible, t, per_scenario)[..., 0],
        )

    def rate_of(self, entry: torch.Tensor) -> torch.Tensor:
        """[B, N] rate of each satellite's choice, ``entry`` [B, N] its index within a slot's [N, L+2] table: one
        flat lookup (a gather along the last dim of an expanded or indexed table costs several times more)."""
        return self.table.view(-1).index_select(0, (entry + self.offset[:, None]).view(-1)).view(entry.shape)


def limit_station_antennas(is_down: torch.Tensor, slot: SlotLinks, antennas: int) -> torch.Tensor:
    """Downlinks a station can serve: at most ``antennas`` per station, highest elevation first."""
    n = is_down.shape[1]
    station = slot.best_station
    g_count = int(station.max()) + 1
    group = torch.where(is_down, station, g_count)
    # rank by elevation inside each station: sort by (station, -elevation)
    elev_rank = torch.argsort(torch.argsort(-slot.best_elevation, dim=1), dim=1)
    order = torch.argsort(group * n + elev_rank, dim=1)
    sorted_group = group.gather(1, order)
    ones = torch.ones_like(sorted_group)
    position = segmented_cumsum(ones, sorted_group, g_count + 1)
    served = torch.zeros_like(is_down).scatter_(1, order, position <= antennas)
    return is_down & served


def same_slot_downlinks(
    entries: tuple[torch.Tensor, torch.Tensor, Cost, torch.Tensor, torch.Tensor, torch.Tensor],
    relays: tuple[torch.Tensor, torch.Tensor, torch.Tensor],
    spare_gbit: torch.Tensor,
    energy_gbit: torch.Tensor,
    key_span: int,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Reading (a) of transmission mode 2 (``env.relay_credit=same_slot``): a relay that downlinks in this
    slot sends on to its station, in serving order, the missions it accepted in the slot while the rest of
    its SGL capacity (``spare_gbit`` [B, N]) and of its energy above E_min after the slot's nominal load,
    transmissions and receptions (``energy_gbit``, as volume at its SGL rate) last. Accepted missions queue
    behind the relay's own stored ones (they arrive during the slot), so a relay whose own queue did not go
    out whole sends none of them on; storage needs no test (they were accepted within it, and leave again).

    ``entries``: the buffer's holder, serving key, volume cost, and the sent, accepted and receiver [B, W] of
    the slot; ``relays``: each satellite's accepted volume, stored mission count and whether it downlinks
    ([B, N]). Returns the bool [B, W] mask of the missions sent on and the [B, N] volume each relay sent on.
    """
    holder, key, volume_cost, sent, accepted, receiver = entries
    accepted64, stored_count, downlinking = relays
    batch, n = downlinking.shape
    sent_count = torch.zeros(batch, n + 1, dtype=torch.long, device=holder.device)
    sent_count.scatter_add_(1, holder, sent.long())
    forwarding = downlinking & (sent_count[:, :n] == stored_count)
    limit = torch.minimum(spare_gbit.clamp_min(0.0), energy_gbit.clamp_min(0.0) * (1 - 1e-9)) * forwarding
    part = accepted & torch.cat((forwarding, torch.zeros_like(forwarding[:, :1])), 1).gather(1, receiver)
    forwarded, (forwarded64,) = in_order_within(
        part, receiver, key, [volume_cost], [limit], [accepted64 * forwarding], n, key_span
    )
    return forwarded, forwarded64


def store_forward_credit(
    state: TensorDict,
    entries: tuple[torch.Tensor, torch.Tensor, torch.Tensor],
    no_sgl: torch.Tensor,
    downlinks: tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor],
    tables: StaticTables,
    used: int,
) -> torch.Tensor:
    """Reading (b) of transmission mode 2 (``env.relay_credit=store_forward``): the credit of eq. BMS_pro /
    TMS_pro for a downlink in a later slot than the relay decision that earned it.

    Every stored mission carries ``credit_slot``: the slot in which its origin relayed it while the origin
    had no SGL (``no_sgl`` [B, N], Ce~ = 0), or -1. A mission the slot accepts gets this slot if its sender
    originated it and had no SGL, else -1, so a further hop forfeits the credit (the chosen relay did not
    deliver it). A downlinked mission with a credit slot t0 pays its volume to its origin at lag t - t0
    (1..L, L = longest survival - 1: a mission relayed in slot t0 can be downlinked at most Rs - 1 slots
    later). ``entries``: the buffer's holder (still the senders), origin and accepted mask [B, W];
    ``downlinks``: row, column, origin and volume of the slot's downlinked entries. Returns the [B, N, L]
    credits by lag (the learner pays each to the decision that earned it: hicms.algorithms.a2c)."""
    holder, origin, accepted = entries
    row, col, d_origin, d_volume = downlinks
    batch, n = no_sgl.shape
    lags = max(tables.max_survival - 1, 1)
    now = state["t"]
    credit_slot = state["credit_slot"][:, :used]
    slot = at_entries(credit_slot, row, col)
    lag = (now[row] - slot).clamp(1, lags)
    credit = torch.zeros(batch * n * lags, dtype=d_volume.dtype, device=d_volume.device)
    credit.index_add_(0, (row * n + d_origin) * lags + lag - 1, d_volume * (slot >= 0))
    sender_no_sgl = torch.cat((no_sgl, torch.zeros_like(no_sgl[:, :1])), 1).gather(1, holder)
    earned_slot = torch.where((origin == holder) & sender_no_sgl, now[:, None], -1)
    torch.where(accepted, earned_slot, credit_slot, out=credit_slot)
    return credit.view(batch, n, lags).float()


def step_slot(
    state: TensorDict,
    choice: torch.Tensor,
    tables: StaticTables,
    counters: TensorDict,
    antennas: int | None,
    key_span: int,
    used: int | None = None,
    relay_credit: str = "unconditional",
    links: LinkTables | None = None,
) -> dict[str, torch.Tensor]:
    """Advance every scenario by one slot under per-satellite choices [B, N]; returns per-satellite volumes.
    ``used``: every buffer column from there on is free (``collect`` returns it; found by a scan if None);
    the step only frees columns, so the bound still holds after it. ``relay_credit`` (``RELAY_CREDITS``)
    decides what a relay decision earns its sender (``origin_credit_gbit`` now, and under "store_forward"
    ``deferred_credit_gbit`` [B, N, L]: what earlier decisions earned, by how many slots ago, 1..L) and,
    under "same_slot", lets a downlinking relay send on what it accepted (``same_slot_downlinks``).
    ``links``: each scenario's own realized links [B, T, ...] (``hicms.env.faults``); None: the plan's, in
    ``tables``."""
    batch, n = choice.shape
    t = state["t"].clamp(max=tables.n_slots - 1)
    slot = SlotLinks.of(tables if links is None else links, t, per_scenario=links is not None)
    # only the buffer's used columns take part (the rest are free): views, not copies
    used = used_width(state["holder"], n) if used is None else used
    holder, key, volume, units = (state[name][:, :used] for name in ("holder", "key", "volume", "units"))
    battery = state["battery_j"]

    # per-satellite link decisions ([B, N])
    # each satellite's (choice) entry of the [N, L + 2] tables, and of this slot's [N, L + 2] rates: flat
    # lookups (a gather along the last dim of an expanded or indexed table costs several times more)
    n_choices = tables.choice_target.shape[1]
    low, high = (int(x) for x in torch.aminmax(choice))
    if low < 0 or high >= n_choices:  # a flat lookup would read another satellite's entry
        raise ValueError(
            f"a satellite's choice lies outside [0, {n_choices - 1}] (choices {low}..{high}): an "
            f"out-of-range action reached the step (env.check_actions=false trusts the policy)"
        )
    entry = torch.arange(0, n * n_choices, n_choices, device=choice.device) + choice
    target = tables.choice_target.view(-1).index_select(0, entry.view(-1)).view(batch, n)
    rate = slot.rate_of(entry)
    is_down = choice == 0
    if antennas is not None:
        is_down = limit_station_antennas(is_down, slot, antennas)
    is_relay = target >= 0
    sending = (is_down | is_relay) & (rate > 0)
    tx_w = torch.where(is_down, tables.sgl_tx_w, tables.isl_tx_w)
    headroom_j = (battery - tables.nominal_j - tables.battery_min).clamp_min(0.0)
    energy_gbit = headroom_j / tx_w.clamp_min(1e-12) * rate / 1e3
    capacity_gbit = slot_volume_gbit(rate, tables.slot_s)
    # masks applied as products, exact because every factor is finite (rates are never NaN: the tables fill
    # unset rates with 0): torch.where is slow on CPU
    send_limit = torch.minimum(capacity_gbit.double(), energy_gbit * (1 - 1e-9)) * sending
    # what each satellite does with its queue, one code per holder: a relay's index, N + 1 for a downlink, N
    # for no transmission (and for free entries); one gather tells every entry its fate
    down_code = (is_down & sending) + n
    action_of = torch.cat(
        (down_code + (target - n) * (is_relay & sending), torch.full_like(target[:, :1], n)), 1
    )
    rx_j_per_gbit = torch.cat(
        (1e3 / rate.clamp_min(1e-9).double() * tables.rx_w, torch.zeros_like(battery[:, :1])), 1
    )
    fate = action_of.gather(1, holder)

    # senders: each sending satellite's queue in serving order while capacity and energy last
    storage64 = state["stored_gbit"]
    volume_cost = Cost(volume, units=units)  # float64 volumes and whole-bit units kept in the state
    sent, sent64 = queues_within(
        holder, key, volume_cost, send_limit, sending, state["stored_count"], storage64, n, key_span
    )
    downlinked = sent & (fate == n + 1)
    offered = sent ^ downlinked
    sent_gbit = sent64.float()
    down64 = sent64 * is_down
    down_gbit = down64.float()
    tx_j = sent64 * 1e3 / rate.clamp_min(1e-9).double() * tx_w  # 0 where nothing was sent

    # relays: offered missions (from all their senders) in serving order while storage and energy last
    receiver = fate.clamp(max=n)
    free_gbit = tables.storage_max.double() - storage64 + down64
    rx_budget = (battery - tables.nominal_j - tx_j - tables.battery_min).clamp_min(0.0)
    # what each relay is offered, from its senders' totals ([B, N] scatters instead of buffer-wide ones)
    offered64 = sent64 * ~is_down
    offered_rx_j = offered64 * rx_j_per_gbit[:, :n]
    into = action_of[:, :n].clamp(max=n)
    totals = [
        torch.zeros_like(rx_j_per_gbit).scatter_add_(1, into, v)[:, :n] for v in (offered64, offered_rx_j)
    ]
    rx_j_each = Cost(
        volume, table=rx_j_per_gbit, index=holder
    )  # J per mission: its volume at its sender's rate
    accepted, (accepted64, rx_j, rejected64) = in_order_within(
        offered,
        receiver,
        key,
        [volume_cost, rx_j_each],
        [free_gbit, rx_budget],
        totals,
        n,
        key_span,
        unfit_by=holder,
    )
    rejected_gbit = rejected64.float()  # by sender

    delivered, deliverer = downlinked, holder
    if relay_credit == "same_slot":
        spare_j = battery - tables.nominal_j - tx_j - rx_j - tables.battery_min
        forwarded, forwarded64 = same_slot_downlinks(
            (holder, key, volume_cost, sent, accepted, receiver),
            (accepted64, state["stored_count"], is_down & sending),
            capacity_gbit.double() - down64,
            spare_j / tx_w.clamp_min(1e-12) * rate / 1e3,
            key_span,
        )
        delivered, deliverer = downlinked | forwarded, torch.where(forwarded, receiver, holder)
        down64 = down64 + forwarded64
        down_gbit, sent_gbit = down64.float(), (sent64 + forwarded64).float()
        tx_j = tx_j + forwarded64 * 1e3 / rate.clamp_min(1e-9).double() * tx_w

    # what the deliveries completed: counters from the (few) delivered entries only
    origin = state["origin"][:, :used]
    row, col = delivered.nonzero(as_tuple=True)
    d_origin, d_holder, d_volume = (at_entries(x, row, col) for x in (origin, deliverer, volume))
    origin_credit = torch.zeros(batch * n, dtype=volume.dtype, device=volume.device)
    out_credit = {}
    if relay_credit == "unconditional":
        relayed = d_origin != d_holder
        origin_credit.index_add_(0, row * n + d_origin, torch.where(relayed, d_volume, 0.0))
    elif relay_credit != "none":
        # eq. BMS_pro / TMS_pro: a relay decision earns its sender the volume the chosen relay downlinks of
        # the missions the sender originated and sent while it had no SGL (Ce~ = 0)
        no_sgl = ~slot.has_sgl
        if relay_credit == "same_slot":
            sender = at_entries(holder, row, col)
            earned = at_entries(forwarded, row, col) & (d_origin == sender) & no_sgl[row, sender]
            origin_credit.index_add_(0, row * n + d_origin, d_volume * earned)
        else:
            out_credit["deferred_credit_gbit"] = store_forward_credit(
                state, (holder, origin, accepted), no_sgl, (row, col, d_origin, d_volume), tables, used
            )
    origin_credit = origin_credit.view(batch, n).float()
    k = tables.domain_is_cm.shape[0]
    pair = row * (k * k) + tables.sat_domain[d_holder] * k + tables.sat_domain[d_origin]
    matrix = torch.bincount(pair, minlength=batch * k * k).view(batch, k, k)
    burst = tables.class_burst[at_entries(state["cls"], row, col)]
    completed = torch.bincount(row, minlength=batch)
    completed_burst = torch.bincount(row[burst], minlength=batch)
    counters["completed_matrix"] += matrix
    counters["completed"] += completed
    counters["completed_burst"] += completed_burst
    counters["completed_common"] += completed - completed_burst
    counters["slot_completed"] = completed

    # a stored mission whose deadline is the next slot expires unless it was downlinked; a freed entry gets a
    # deadline no slot reaches. The used columns are updated in place (holder and deadline are views of them)
    deadline = state["deadline"][:, :used]
    gone = (deadline <= state["t"][:, None] + 1) | delivered  # free entries' deadlines are never reached
    n_expired = gone.sum(1) - completed
    counters["expired"] += n_expired
    counters["slot_expired"] = n_expired
    # masked_fill_ is slower than a where with a 0-d value
    free, never = (
        torch.full((), value, dtype=torch.long, device=holder.device) for value in (n, FREE_DEADLINE)
    )
    torch.where(gone, free, torch.where(accepted, receiver, holder, out=holder), out=holder)
    torch.where(gone, never, deadline, out=deadline)
    occupancy(state, n, used)

    harvest = tables.harvest_j[t]
    drained = (battery - tables.nominal_j - tx_j - rx_j).clamp_min(0.0)
    state["battery_j"] = torch.minimum(drained + harvest, tables.battery_max)
    state["t"] = state["t"] + 1
    return {
        "sent_gbit": sent_gbit,
        "downlinked_gbit": down_gbit,
        "origin_credit_gbit": origin_credit,
        "rejected_gbit": rejected_gbit,
        "tx_j": tx_j,
        "rx_j": rx_j,
        "storage_before_gbit": storage64.float(),
        **out_credit,
    }
