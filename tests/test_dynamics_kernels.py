"""The step's vectorized kernels against plain references: the sort permutation, the entry lookup and the
"in serving order while it fits" admission, on random inputs small enough to check entry by entry."""

from __future__ import annotations

import pytest
import torch

from hicms.env import admission
from hicms.env.admission import UNITS, Cost, at_entries, in_order_within, queues_within, sort_order


@pytest.mark.parametrize("size", [0, 1, 2, 7, 1000])
@pytest.mark.parametrize(
    ("bound_bits", "dtype"),
    [
        (12, torch.long),
        (12, torch.int32),
        (30, torch.int32),
        (40, torch.long),
        (53, torch.long),
        (54, torch.long),
        (62, torch.long),
    ],
)
def test_sort_order_is_the_ascending_permutation(size, bound_bits, dtype):
    """1000 keys take 10 position bits: a 53-bit bound packs into exactly 63 bits (numpy), 54 does not."""
    gen = torch.Generator().manual_seed(size + bound_bits)
    bound = 2**bound_bits
    spacing = bound // (4 * size + 1)
    keys = torch.randperm(4 * size + 1, generator=gen)[:size] * spacing
    keys[:1] = bound - 1  # the largest key the bound allows
    keys = keys.to(dtype)
    order = sort_order(keys, bound)
    assert order.dtype == torch.long
    assert torch.equal(keys[order], torch.sort(keys).values)
    assert torch.equal(torch.sort(order).values, torch.arange(size))


def test_at_entries_reads_contiguous_narrowed_and_strided_tensors():
    gen = torch.Generator().manual_seed(0)
    base = torch.randn(5, 9, generator=gen)
    row = torch.tensor([0, 4, 2, 2, 4])
    col = torch.tensor([0, 5, 1, 3, 0])
    for x in (base, base[:, :6], base.t().contiguous().t()[:, :6], base[1:, :6]):
        r = row.clamp(max=x.shape[0] - 1)
        assert torch.equal(at_entries(x, r, col), x[r, col])


def reference_admission(part, group, key, costs, limit, n_sats):
    """Per scenario and group, entries in key order; an entry fits while every running cost stays within its
    budget (whole units, as the step counts them), and the first that does not stops its group."""
    batch, width = group.shape
    fits = torch.zeros(batch, width, dtype=torch.bool)
    for b in range(batch):
        for g in range(n_sats):
            entries = [w for w in range(width) if bool(part[b, w]) and int(group[b, w]) == g]
            entries.sort(key=lambda w: int(key[b, w]))
            used = [0] * len(costs)
            for w in entries:
                units = [round(float(c[b, w]) * UNITS) for c in costs]
                if any(
                    u + s > int(float(lim[b, g]) * UNITS)
                    for u, s, lim in zip(units, used, limit, strict=True)
                ):
                    break
                used = [u + s for u, s in zip(units, used, strict=True)]
                fits[b, w] = True
    return fits


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("key_bits", [None, 40, 58])
def test_in_order_within_matches_the_entry_by_entry_reference(seed, key_bits):
    """Ranks dense or spread over wide bounds (the flat sort packs (segment, rank, position) in 63 bits where
    it can, and sorts with torch otherwise)."""
    gen = torch.Generator().manual_seed(seed)
    batch, width, n_sats, spare = 3, 40, 5, 7

    def narrowed(x):  # the step passes the buffer's used columns: views of wider tensors
        wide = torch.zeros((x.shape[0], x.shape[1] + spare), dtype=x.dtype)
        wide[:, : x.shape[1]] = x
        return wide[:, : x.shape[1]]

    part = torch.rand(batch, width, generator=gen) < 0.7
    group = torch.where(part, torch.randint(0, n_sats, (batch, width), generator=gen), n_sats)
    key = torch.stack([torch.randperm(width, generator=gen) for _ in range(batch)])
    key_span = width if key_bits is None else 2**key_bits
    if (
        key_bits is not None
    ):  # ranks spread over the whole bound, its largest value taken: the high bits count
        key = key * (key_span // width)
        key[key == key.max(1, keepdim=True).values] = key_span - 1
    volume = torch.randint(1, 4, (batch, width), generator=gen).double() * 0.5
    rate = torch.rand(batch, n_sats + 1, generator=gen).double() + 0.5
    sender = torch.randint(0, n_sats, (batch, width), generator=gen)
    energy = volume * rate.gather(1, sender)
    totals = [
        torch.zeros(batch, n_sats + 1, dtype=torch.float64).scatter_add_(1, group, torch.where(part, c, 0.0))[
            :, :n_sats
        ]
        for c in (volume, energy)
    ]
    # budgets around the groups' totals: some groups fit whole, some stop part way
    limit = [t * torch.rand(batch, n_sats, generator=gen).double() * 1.4 for t in totals]
    # and one tight group whose volume budget is exactly its first two missions in serving order
    g = int(torch.bincount(group[0][part[0]], minlength=n_sats).argmax())  # scenario 0's largest queue
    members = [w for w in torch.argsort(key[0]).tolist() if bool(part[0, w]) and int(group[0, w]) == g]
    exact = float(volume[0, members[0]] + volume[0, members[1]])
    limit[0][0, g], limit[1][0, g] = exact, 1e9
    assert len(members) >= 3 and float(totals[0][0, g]) > exact  # tight: through the integer running sums
    costs = [
        Cost(narrowed(volume), units=narrowed((volume * UNITS).round().long())),
        Cost(narrowed(volume), table=rate, index=narrowed(sender)),
    ]
    fits, sums = in_order_within(
        narrowed(part),
        narrowed(group),
        narrowed(key),
        costs,
        limit,
        totals,
        n_sats,
        key_span,
        unfit_by=narrowed(sender),
    )
    expected = reference_admission(part, group, key, [volume, energy], limit, n_sats)
    assert torch.equal(fits, expected)
    assert fits[0, members].tolist()[:3] == [True, True, False]
    for value, total in zip((volume, energy), sums[:2], strict=True):
        fitted = torch.zeros(batch, n_sats + 1, dtype=torch.float64).scatter_add_(
            1, group, torch.where(fits, value, 0.0)
        )
        torch.testing.assert_close(total, fitted[:, :n_sats], rtol=0, atol=1e-9)
    # the volume of the participants that did not fit, by sender
    unfit = torch.zeros(batch, n_sats, dtype=torch.float64).scatter_add_(
        1, sender, torch.where(part & ~fits, volume, 0.0)
    )
    torch.testing.assert_close(sums[2], unfit, rtol=0, atol=1e-9)


def random_queues(gen, batch, width, n_sats, volume):
    """A buffer of whole queues as the state keeps it: holders (N on ~20 % free entries), unique ranks, and
    each satellite's entry count and summed volume (in buffer order, as ``occupancy`` sums it)."""
    holder = torch.randint(0, n_sats, (batch, width), generator=gen)
    holder[torch.rand(batch, width, generator=gen) < 0.2] = n_sats
    key = torch.stack([torch.randperm(width, generator=gen) for _ in range(batch)])
    counts = torch.zeros(batch, n_sats + 1, dtype=torch.long).scatter_add_(1, holder, torch.ones_like(holder))
    totals = torch.zeros(batch, n_sats + 1, dtype=torch.float64).scatter_add_(1, holder, volume)
    active = torch.rand(batch, n_sats, generator=gen) < 0.8
    return holder, key, counts[:, :n_sats], totals[:, :n_sats], active


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize(("row_sort_share", "key_bits"), [(0.0, None), (2.0, None), (0.0, 54), (0.0, 55)])
def test_queues_within_matches_the_entry_by_entry_reference(seed, row_sort_share, key_bits, monkeypatch):
    """Both paths of the sender admission: whole queues sorted by (holder, rank, column) (share 0: always)
    and the general admission (share 2; and keys too wide for the 63-bit packing). With 5 satellites
    (holders up to 5: 3 bits) and 40 columns (6 bits), a 2^54 key bound packs into exactly 63 bits; 2^55
    does not."""
    monkeypatch.setattr(admission, "ROW_SORT_SHARE", row_sort_share)
    if row_sort_share == 0.0 and key_bits != 55:  # the queue path must run: the general admission may not

        def general_admission(*args, **kwargs):
            raise AssertionError("queues_within fell back to in_order_within")

        monkeypatch.setattr(admission, "in_order_within", general_admission)
    gen = torch.Generator().manual_seed(200 + seed)
    batch, width, n_sats = 3, 40, 5
    volume = torch.randint(1, 4, (batch, width), generator=gen).double() * 0.5
    holder, key, counts, totals, active = random_queues(gen, batch, width, n_sats, volume)
    key_span = width if key_bits is None else 2**key_bits
    if (
        key_bits is not None
    ):  # ranks spread over the whole bound, its largest value taken: the high bits count
        key = key * (key_span // width)
        key[key == key.max(1, keepdim=True).values] = key_span - 1
    limit = totals * torch.rand(batch, n_sats, generator=gen).double() * 1.4
    # one active queue whose budget is exactly its first two missions in serving order
    g = int(torch.bincount(holder[0][holder[0] < n_sats], minlength=n_sats).argmax())
    active[0, g] = True
    members = [w for w in torch.argsort(key[0]).tolist() if int(holder[0, w]) == g]
    limit[0, g] = float(volume[0, members[0]] + volume[0, members[1]])
    assert len(members) >= 3
    cost = Cost(volume, units=(volume * UNITS).round().long())
    sent, sent_volume = queues_within(holder, key, cost, limit, active, counts, totals, n_sats, key_span)
    part = torch.cat((active, torch.zeros(batch, 1, dtype=torch.bool)), 1).gather(1, holder)
    expected = reference_admission(part, holder, key, [volume], [limit], n_sats)
    assert torch.equal(sent, expected)
    assert sent[0, members].tolist()[:3] == [True, True, False]
    fitted = torch.zeros(batch, n_sats + 1, dtype=torch.float64).scatter_add_(
        1, holder, torch.where(sent, volume, 0.0)
    )
    torch.testing.assert_close(sent_volume, fitted[:, :n_sats], rtol=0, atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_both_sender_paths_agree_bit_for_bit(seed, monkeypatch):
    """Whole queues sorted and the general admission give the same mask and bitwise the same sums (float
    sums of the same entries in the same order), so which one runs, which depends on the whole batch,
    cannot change a scenario's rollout."""
    gen = torch.Generator().manual_seed(100 + seed)
    batch, width, n_sats = 4, 240, 4  # long queues: a different summation order would show in the bits
    # full 53-bit mantissas (a float32 draw widened to float64 sums exactly, in any order, over 240 entries)
    volume = torch.rand(batch, width, generator=gen, dtype=torch.float64) * 3
    holder, key, counts, totals, active = random_queues(gen, batch, width, n_sats, volume)
    limit = totals * (torch.rand(batch, n_sats, generator=gen).double() * 0.6 + 0.7)
    cost = Cost(volume, units=(volume * UNITS).round().long())
    results = []
    for share in (0.0, 2.0):
        monkeypatch.setattr(admission, "ROW_SORT_SHARE", share)
        results.append(queues_within(holder, key, cost, limit, active, counts, totals, n_sats, width))
    (sent_rows, sum_rows), (sent_general, sum_general) = results
    assert torch.equal(sent_rows, sent_general)
    assert 0 < int(sent_rows.sum()) < int((holder < n_sats).sum())  # some queues stop part way
    assert torch.equal(sum_rows.view(torch.int64), sum_general.view(torch.int64))


def test_cost_rejects_units_with_a_rate_table():
    value = torch.ones(1, 2, dtype=torch.float64)
    with pytest.raises(ValueError, match="units"):
        Cost(
            value,
            units=torch.ones(1, 2, dtype=torch.long),
            table=torch.ones(1, 3),
            index=torch.zeros(1, 2).long(),
        )
    with pytest.raises(ValueError, match="index"):
        Cost(value, table=torch.ones(1, 3))
