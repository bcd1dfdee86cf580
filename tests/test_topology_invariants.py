"""Structure invariants of the topology over every scenario: +Grid ISLs, CSs, auxiliary domains and IDLs.

The topology depends on slot 0 only: the K = 2..6 plans are built for 24 slots (enough for the link-state
checks) and the mega (5,046 satellites) and gen2 (39,596) scenarios for one, which keeps this fast.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
import torch

from hicms.config import compose, plan_config
from hicms.network.contact_plan import build_contact_plan
from hicms.network.topology import KIND_IDL, KIND_INTER_PLANE, KIND_INTRA_PLANE, match_by_proximity

SCENARIOS = {
    **{
        name: [f"scenario={name}", "time.n_slots=24"] for name in ("k2", "k3", "k4", "k4_gps_tle", "k5", "k6")
    },
    "mega": ["scenario=mega", "time.n_slots=1"],
    "gen2": ["scenario=gen2", "time.n_slots=1"],
}


@pytest.fixture(scope="module", params=list(SCENARIOS))
def plan(request):
    return build_contact_plan(plan_config(compose(SCENARIOS[request.param])))


def neighbours(plan, kind: int) -> dict[int, list[int]]:
    """Each satellite's partners over links of one kind."""
    out: dict[int, list[int]] = defaultdict(list)
    for (a, b), k in zip(plan.topology.edges.tolist(), plan.topology.edge_kind.tolist(), strict=True):
        if k == kind:
            out[a].append(b)
            out[b].append(a)
    return out


def test_edges_are_unique_ordered_pairs(plan):
    edges = plan.topology.edges.numpy()
    assert (edges[:, 0] < edges[:, 1]).all()
    assert len({tuple(e) for e in edges.tolist()}) == len(edges)  # no repeated partner on any link
    assert plan.link_feasible.shape == plan.link_rate_mbps.shape == (plan.n_slots, len(edges))


def test_intra_plane_isls_are_a_ring_per_plane(plan):
    topo = plan.topology
    domain, plane, slot = topo.sat_domain.numpy(), topo.sat_plane.numpy(), topo.sat_slot.numpy()
    intra = neighbours(plan, KIND_INTRA_PLANE)
    for n in range(plan.n_sats):
        s_count = plan.domains[domain[n]].constellation.sats_per_plane
        partners = intra[n]
        assert all(domain[m] == domain[n] and plane[m] == plane[n] for m in partners)
        if s_count >= 3:
            assert len(set(partners)) == len(partners) == 2
            assert sorted((slot[m] - slot[n]) % s_count for m in partners) == [1, s_count - 1]


def test_inter_plane_isls_join_adjacent_planes_and_respect_the_star_seam(plan):
    topo = plan.topology
    domain, plane, slot = topo.sat_domain.numpy(), topo.sat_plane.numpy(), topo.sat_slot.numpy()
    inter = neighbours(plan, KIND_INTER_PLANE)
    for n in range(plan.n_sats):
        con = plan.domains[domain[n]].constellation
        partners = inter[n]
        assert len(set(partners)) == len(partners) <= 2
        for m in partners:
            assert domain[m] == domain[n]
            gap = (plane[m] - plane[n]) % con.planes
            assert gap in (1, con.planes - 1)
            seam = {plane[m], plane[n]} == {0, con.planes - 1} and con.planes > 2
            if seam:
                assert con.pattern == "delta", "a star pattern has no ISL across its counter-rotating seam"
                last, first = (n, m) if plane[n] == con.planes - 1 else (m, n)
                assert slot[first] == (slot[last] + con.phasing) % con.sats_per_plane
            else:
                assert slot[m] == slot[n]
        if con.pattern == "delta" and con.planes >= 3:
            assert len(partners) == 2
        if con.pattern == "star" and con.planes >= 2:
            assert len(partners) == (1 if plane[n] in (0, con.planes - 1) else 2)


def test_link_counts_follow_the_grid_arithmetic(plan):
    intra = inter = 0
    for domain in plan.domains:
        p, s = domain.constellation.planes, domain.constellation.sats_per_plane
        intra += p * s if s >= 3 else p * (s // 2)
        if domain.constellation.pattern == "star" or p <= 2:
            inter += (p - 1) * s
        else:
            inter += p * s
    n_cs = min(d.constellation.n_sats for d in plan.domains)
    k = plan.n_domains
    pairs = k * (k - 1) // 2 if k <= 3 else k
    counts = torch.bincount(plan.topology.edge_kind, minlength=3).tolist()
    assert counts == [intra, inter, pairs * n_cs]


def test_k3_link_counts_by_hand():
    # D1 star 6 x 11: 66 intra + 5 x 11 inter; D2 delta 8 x 6: 48 + 48; D3 delta 3 x 8: 24 + 24;
    # 24 CSs per domain (D3 is the smallest), 3 domain pairs: 72 IDLs
    plan = build_contact_plan(plan_config(compose(["scenario=k3", "time.n_slots=1"])))
    kinds = torch.bincount(plan.topology.edge_kind, minlength=3).tolist()
    assert kinds == [138, 127, 72]
    assert kinds[0] + kinds[1] == 265


def test_cs_counts_and_equal_intervals(plan):
    topo = plan.topology
    sizes = [d.constellation.n_sats for d in plan.domains]
    n_cs = min(sizes)
    for k, size in enumerate(sizes):
        in_domain = torch.nonzero(topo.sat_domain == k).squeeze(1)
        local = torch.nonzero(topo.sat_is_cs[in_domain]).squeeze(1).numpy()
        assert len(local) == n_cs
        np.testing.assert_array_equal(local, (np.arange(n_cs) * size) // n_cs)


def test_auxiliary_domains(plan):
    k = plan.n_domains
    aux = [set(row[row >= 0].tolist()) for row in plan.topology.aux_domain]
    for d, partners in enumerate(aux):
        assert d not in partners
        assert all(d in aux[p] for p in partners)  # symmetric
        if k <= 3:
            assert partners == set(range(k)) - {d}
        else:
            assert partners == {(d - 1) % k, (d + 1) % k}  # the default ring in config order


def test_each_cs_has_one_idl_per_auxiliary_domain(plan):
    topo = plan.topology
    domain, is_cs = topo.sat_domain.numpy(), topo.sat_is_cs.numpy()
    idl = neighbours(plan, KIND_IDL)
    for n in range(plan.n_sats):
        partner_domains = [domain[m] for m in idl[n]]
        if not is_cs[n]:
            assert partner_domains == []
            continue
        assert all(is_cs[m] for m in idl[n])
        expected = sorted(a for a in topo.aux_domain[domain[n]].tolist() if a >= 0)
        assert sorted(partner_domains) == expected  # one per auxiliary domain, none repeated


def test_idl_matching_is_one_to_one_and_takes_the_nearest_pair_first(plan):
    topo = plan.topology
    idl = topo.edges[topo.edge_kind == KIND_IDL]
    domain = topo.sat_domain
    pos0 = plan.sat_pos_eci_km[0]
    for a, b in {tuple(sorted(x)) for x in torch.stack((domain[idl[:, 0]], domain[idl[:, 1]]), 1).tolist()}:
        pair = idl[
            ((domain[idl[:, 0]] == a) & (domain[idl[:, 1]] == b))
            | ((domain[idl[:, 0]] == b) & (domain[idl[:, 1]] == a))
        ]
        assert len(set(pair[:, 0].tolist())) == len(set(pair[:, 1].tolist())) == len(pair)
        cs_a = torch.nonzero((domain == a) & topo.sat_is_cs).squeeze(1)
        cs_b = torch.nonzero((domain == b) & topo.sat_is_cs).squeeze(1)
        dist = torch.cdist(pos0[cs_a], pos0[cs_b])
        i, j = divmod(int(torch.argmin(dist)), len(cs_b))
        nearest = tuple(sorted((int(cs_a[i]), int(cs_b[j]))))
        assert nearest in {tuple(e) for e in pair.tolist()}


def test_relay_tables_point_at_their_links(plan):
    topo = plan.topology
    sats = torch.arange(plan.n_sats)[:, None].expand_as(topo.relay_sat)
    present = topo.relay_sat >= 0
    assert ((topo.relay_edge >= 0) == present).all()
    ends = topo.edges[topo.relay_edge[present]]
    pair = torch.stack((sats[present], topo.relay_sat[present]), 1).sort(1).values
    assert torch.equal(ends, pair)


def test_link_states_are_consistent(plan):
    feasible, rate = plan.link_feasible, plan.link_rate_mbps
    assert ((rate > 0) == feasible).all()
    assert rate[feasible].min() >= 80.0 and rate.max() <= 160.0
    # intra-plane neighbours of a circular Walker plane stay 360/S deg apart: feasible at every slot or never
    for k, domain in enumerate(plan.domains):
        con = domain.constellation
        if con.source != "walker":
            continue
        topo = plan.topology
        edges = (topo.edge_kind == KIND_INTRA_PLANE) & (topo.sat_domain[topo.edges[:, 0]] == k)
        half_theta_max = np.arccos((6378.137 + plan.los_margin_km) / (6378.137 + con.altitude_km))
        visible = 2.0 * np.pi / con.sats_per_plane <= 2.0 * half_theta_max
        assert (feasible[:, edges] == visible).all()


def nearest_free_pair_n_times(pos_a: torch.Tensor, pos_b: torch.Tensor) -> torch.Tensor:
    """The matching by its definition: n times, the nearest pair of free ends (argmin: the first on a tie)."""
    n = pos_a.shape[0]
    dist = torch.cdist(pos_a, pos_b)
    partner = torch.full((n,), -1, dtype=torch.long)
    for _ in range(n):
        i, j = divmod(int(torch.argmin(dist)), n)
        partner[i] = j
        dist[i, :] = torch.inf
        dist[:, j] = torch.inf
    return partner


@pytest.mark.parametrize("seed", range(5))
def test_idl_matching_equals_its_definition_ties_included(seed):
    gen = torch.Generator().manual_seed(seed)
    n = 40
    pos_a = torch.randn(n, 3, generator=gen, dtype=torch.float64) * 7000.0
    # half of b on a coarse grid, so that equal distances (ties) occur
    pos_b = torch.randn(n, 3, generator=gen, dtype=torch.float64) * 7000.0
    pos_b[: n // 2] = torch.round(pos_b[: n // 2] / 5000.0) * 5000.0
    pos_a[: n // 4] = torch.round(pos_a[: n // 4] / 5000.0) * 5000.0
    got = match_by_proximity(pos_a, pos_b)
    assert torch.equal(got, nearest_free_pair_n_times(pos_a, pos_b))
    assert sorted(got.tolist()) == list(range(n))
