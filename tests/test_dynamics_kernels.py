"""The step's vectorized kernels against plain references: the sort permutation, the entry lookup and the
"in serving order while it fits" admission, on random inputs small enough to check entry by entry."""

from __future__ import annotations

import pytest
import torch

from hicms.env.dynamics import UNITS, Cost, at_entries, in_order_within, sort_order


@pytest.mark.parametrize("size", [0, 1, 2, 7, 1000])
@pytest.mark.parametrize("bound_bits", [12, 40, 62])
def test_sort_order_is_the_ascending_permutation(size, bound_bits):
    gen = torch.Generator().manual_seed(size + bound_bits)
    bound = 2**bound_bits
    keys = torch.randperm(min(bound, 4 * size + 1), generator=gen)[:size] * (bound // (4 * size + 1))
    order = sort_order(keys, bound)  # 62-bit bounds leave no room for packed positions: the torch.sort path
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
                if any(u + s > int(float(lim[b, g]) * UNITS) for u, s, lim in zip(units, used, limit, strict=True)):
                    break
                used = [u + s for u, s in zip(units, used, strict=True)]
                fits[b, w] = True
    return fits


@pytest.mark.parametrize("seed", range(12))
def test_in_order_within_matches_the_entry_by_entry_reference(seed):
    gen = torch.Generator().manual_seed(seed)
    batch, width, n_sats = 3, 40, 5
    part = torch.rand(batch, width, generator=gen) < 0.7
    group = torch.where(part, torch.randint(0, n_sats, (batch, width), generator=gen), n_sats)
    key = torch.stack([torch.randperm(width, generator=gen) for _ in range(batch)])
    volume = torch.randint(1, 4, (batch, width), generator=gen).double() * 0.5
    rate = torch.rand(batch, n_sats + 1, generator=gen).double() + 0.5
    sender = torch.randint(0, n_sats, (batch, width), generator=gen)
    energy = volume * rate.gather(1, sender)
    # budgets around the groups' totals: some groups fit whole, some stop part way, one exactly fits
    totals = [torch.zeros(batch, n_sats + 1, dtype=torch.float64).scatter_add_(1, group, torch.where(part, c, 0.0))
              [:, :n_sats] for c in (volume, energy)]
    limit = [t * torch.rand(batch, n_sats, generator=gen).double() * 1.4 for t in totals]
    limit[0][0, 0] = totals[0][0, 0]
    costs = [Cost(volume, units=(volume * UNITS).round().long()), Cost(volume, table=rate, index=sender)]
    fits, sums = in_order_within(part, group, key, costs, limit, totals, n_sats, width)
    expected = reference_admission(part, group, key, [volume, energy], limit, n_sats)
    assert torch.equal(fits, expected)
    for value, total in zip((volume, energy), sums, strict=True):
        fitted = torch.zeros(batch, n_sats + 1, dtype=torch.float64).scatter_add_(1, group, torch.where(fits, value, 0.0))
        torch.testing.assert_close(total, fitted[:, :n_sats], rtol=0, atol=1e-9)
