"""Topology rules of the paper: +Grid ISLs, cross-domain satellites, auxiliary domains and IDL matching.

Satellites carry one global index, domain-major then plane-major: n = offset[k] + plane * S_k + slot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from hicms.config import ConfigError

ISL_SLOTS = 4  # prev in plane, next in plane, prev plane, next plane ("one satellite, four chains")
KIND_INTRA_PLANE, KIND_INTER_PLANE, KIND_IDL = 0, 1, 2


@dataclass(frozen=True)
class DomainLayout:
    planes: int
    sats_per_plane: int
    phasing: int
    star: bool  # counter-rotating seam: no ISLs between the last and the first plane
    offset: int

    @property
    def n_sats(self) -> int:
        return self.planes * self.sats_per_plane


def isl_neighbours(layout: DomainLayout) -> np.ndarray:
    """Global neighbour indices [N_k, 4] (-1 where absent) of one domain's +Grid.

    Across a delta seam, satellite s of the last plane meets satellite (s + F) mod S of the first plane: the
    Walker phase accumulated over all P planes is F / S of a revolution.
    """
    p_count, s_count, f = layout.planes, layout.sats_per_plane, layout.phasing
    plane = np.repeat(np.arange(p_count), s_count)
    slot = np.tile(np.arange(s_count), p_count)

    def index(p: np.ndarray, s: np.ndarray) -> np.ndarray:
        return layout.offset + p * s_count + np.mod(s, s_count)

    out = np.full((layout.n_sats, ISL_SLOTS), -1, dtype=np.int64)
    if s_count >= 3:
        out[:, 0] = index(plane, slot - 1)
    if s_count >= 2:
        out[:, 1] = index(plane, slot + 1)
    if p_count >= 2:
        has_prev = plane > 0
        out[has_prev, 2] = index(plane[has_prev] - 1, slot[has_prev])
        has_next = plane < p_count - 1
        out[has_next, 3] = index(plane[has_next] + 1, slot[has_next])
        if not layout.star and p_count >= 3:
            first, last = plane == 0, plane == p_count - 1
            out[first, 2] = index(np.full(first.sum(), p_count - 1), slot[first] - f)
            out[last, 3] = index(np.zeros(last.sum(), dtype=np.int64), slot[last] + f)
    return out


def cs_local_indices(n_sats: int, n_cs: int) -> np.ndarray:
    """CSs at equal index intervals: floor(j * N_k / n_cs), j = 0..n_cs-1."""
    return (np.arange(n_cs) * n_sats) // n_cs


def auxiliary_domains(names: list[str], explicit_pairs: list[list[str]] | None) -> list[list[int]]:
    """Each domain's auxiliary domains, sorted: all others for K <= 3, a ring of two for K > 3, or explicit."""
    k = len(names)
    if explicit_pairs is not None:
        pairs = [(names.index(a), names.index(b)) for a, b in explicit_pairs]
    elif k <= 3:
        pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
    else:
        pairs = [(i, (i + 1) % k) for i in range(k)]
    aux: list[set[int]] = [set() for _ in range(k)]
    for i, j in pairs:
        aux[i].add(j)
        aux[j].add(i)
    if k > 3:
        for i, a in enumerate(aux):
            if len(a) > 2:
                raise ConfigError(
                    f"scenario.auxiliary_pairs: domain {names[i]!r} has {len(a)} auxiliary domains; "
                    "with K > 3 each satellite's transceivers allow at most two"
                )
    return [sorted(a) for a in aux]


def match_by_proximity(pos_a: torch.Tensor, pos_b: torch.Tensor) -> torch.Tensor:
    """One-to-one matching of two equal-sized sets [n, 3]: nearest pair first, never repeating a partner.

    Returns ``partner[i]``, the index into ``pos_b`` matched with ``pos_a[i]``. The pairs are visited once in
    order of distance (ties in row-major order), each taken when both ends are free: the same matching as
    taking the nearest free pair n times, in O(n^2 log n) rather than O(n^3) (n is the CS count: tens in the
    paper's scenarios, thousands in a mega-constellation's).
    """
    n = pos_a.shape[0]
    order = torch.argsort(torch.cdist(pos_a, pos_b).reshape(-1), stable=True).tolist()
    partner = [-1] * n
    taken = [False] * n
    matched = 0
    for flat in order:  # a set-up loop over pairs, stopping at the n-th match
        i, j = divmod(flat, n)
        if partner[i] < 0 and not taken[j]:
            partner[i], taken[j] = j, True
            matched += 1
            if matched == n:
                break
    return torch.tensor(partner, dtype=torch.long)


@dataclass
class Topology:
    """The static graph: links as undirected edges and per-satellite relay tables for the action sets."""

    sat_domain: torch.Tensor  # [N] int
    sat_plane: torch.Tensor  # [N] int
    sat_slot: torch.Tensor  # [N] int
    sat_is_cs: torch.Tensor  # [N] bool
    edges: torch.Tensor  # [E, 2] int, first < second
    edge_kind: torch.Tensor  # [E] int: 0 intra-plane ISL, 1 inter-plane ISL, 2 IDL
    relay_sat: torch.Tensor  # [N, 4 + A] int: 4 ISL neighbours then the IDL partner in each auxiliary slot
    relay_edge: torch.Tensor  # [N, 4 + A] int: edge index of each relay, -1 where absent
    aux_domain: torch.Tensor  # [K, A] int: each domain's auxiliary domains, -1 padded

    @property
    def n_aux(self) -> int:
        return self.aux_domain.shape[1]


def build_topology(
    layouts: list[DomainLayout],
    names: list[str],
    explicit_pairs: list[list[str]] | None,
    pos_slot0: torch.Tensor,
) -> Topology:
    """Assemble ISLs, CSs and IDLs from the domains' layouts and the slot-0 positions [N, 3]."""
    n_total = sum(lay.n_sats for lay in layouts)
    neighbours = np.concatenate([isl_neighbours(lay) for lay in layouts])
    sat_domain = np.concatenate([np.full(lay.n_sats, k) for k, lay in enumerate(layouts)])
    sat_plane = np.concatenate([np.repeat(np.arange(lay.planes), lay.sats_per_plane) for lay in layouts])
    sat_slot = np.concatenate([np.tile(np.arange(lay.sats_per_plane), lay.planes) for lay in layouts])

    n_cs = min(lay.n_sats for lay in layouts)
    cs_global = [lay.offset + cs_local_indices(lay.n_sats, n_cs) for lay in layouts]
    is_cs = np.zeros(n_total, dtype=bool)
    is_cs[np.concatenate(cs_global)] = True

    aux = auxiliary_domains(names, explicit_pairs)
    n_aux = max(len(a) for a in aux)
    aux_table = np.full((len(layouts), n_aux), -1, dtype=np.int64)
    idl_partner = np.full((n_total, n_aux), -1, dtype=np.int64)
    for k, aux_k in enumerate(aux):
        aux_table[k, : len(aux_k)] = aux_k
    for k, aux_k in enumerate(aux):
        for k2 in aux_k:
            if k2 < k:
                continue
            partner = match_by_proximity(pos_slot0[cs_global[k]], pos_slot0[cs_global[k2]]).numpy()
            a_k, a_k2 = aux_k.index(k2), aux[k2].index(k)
            idl_partner[cs_global[k], a_k] = cs_global[k2][partner]
            idl_partner[cs_global[k2][partner], a_k2] = cs_global[k]

    relay = np.concatenate([neighbours, idl_partner], axis=1)
    kinds = np.array(
        [KIND_INTRA_PLANE, KIND_INTRA_PLANE, KIND_INTER_PLANE, KIND_INTER_PLANE] + [KIND_IDL] * n_aux
    )
    src = np.repeat(np.arange(n_total), relay.shape[1])
    dst = relay.reshape(-1)
    kind = np.tile(kinds, n_total)
    valid = dst >= 0
    lo, hi = np.minimum(src, dst)[valid], np.maximum(src, dst)[valid]
    pair_key = lo * n_total + hi
    unique_keys, first = np.unique(pair_key, return_index=True)
    edges = np.stack((unique_keys // n_total, unique_keys % n_total), axis=1)
    edge_kind = kind[valid][first]
    key_all = np.minimum(src, dst) * n_total + np.maximum(src, dst)
    relay_edge = np.where(valid, np.searchsorted(unique_keys, key_all), -1).reshape(relay.shape)

    as_long = lambda a: torch.as_tensor(a, dtype=torch.long)  # noqa: E731
    return Topology(
        sat_domain=as_long(sat_domain),
        sat_plane=as_long(sat_plane),
        sat_slot=as_long(sat_slot),
        sat_is_cs=torch.as_tensor(is_cs),
        edges=as_long(edges),
        edge_kind=as_long(edge_kind),
        relay_sat=as_long(relay),
        relay_edge=as_long(relay_edge),
        aux_domain=as_long(aux_table),
    )
