"""Faults beyond the paper (docs/model.md, "Faults"): each episode's realized contact plan.

An episode draws, from its own seeded stream beside its missions', which ISLs and IDLs are down, which
stations are down or in rain and which satellites are in safe mode in each slot, each a two-state Markov
process per element and slot (``faults.*``, conf/faults/). The realized plan is the nominal one with those
links removed and the faded SGL rates: a failed link is infeasible in its slot (masks show it, nothing is sent
over it, the missions stay with their sender), and the env steps on the realized plan's ``LinkTables`` exactly
as it steps on the nominal plan's when there are no faults.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from hicms.config import FaultConfig, OutageConfig
from hicms.env.tables import LinkTables, link_tables
from hicms.network.contact_plan import ContactPlan

# the faults' own entropy beside an episode's seed (numpy SeedSequence): a fault draw never shifts the
# mission draw of the same episode, and the same episode seed always meets the same faults
FAULT_STREAM = 0xFA0175
IDL_KIND = 2  # Topology.edge_kind: 0 intra-plane ISL, 1 inter-plane ISL, 2 IDL


@dataclass
class EpisodeFaults:
    """One episode's faults, per slot ([T, ...] bool, or [B, T, ...] stacked over a batch)."""

    link_down: torch.Tensor  # [T, E]
    station_down: torch.Tensor  # [T, G]
    safe_mode: torch.Tensor  # [T, N]
    rain: torch.Tensor  # [T, G]

    @staticmethod
    def stack(episodes: list[EpisodeFaults]) -> EpisodeFaults:
        return EpisodeFaults(
            *(torch.stack([getattr(e, name) for e in episodes]) for name in EpisodeFaults.__annotations__)
        )


def onset_and_end(mean_fault_s: float, mean_between_s: float, slot_s: float, intensity: float):
    """Per-slot probabilities that a fault starts and that it ends, for faults lasting ``mean_fault_s`` and
    ``mean_between_s`` seconds apart on average (the onset rate times ``intensity``; 0 apart: never); both are
    at most 1 for a configuration ``FaultConfig.check_slot_length`` accepts."""
    onset = 0.0 if mean_between_s == 0 else intensity * slot_s / mean_between_s
    return onset, slot_s / mean_fault_s


def two_state(rng: np.random.Generator, shape: tuple[int, int], onset: float, end: float) -> np.ndarray:
    """[T, n] bool, True while faulted: n independent two-state Markov chains over T slots, faulted in slot 0
    with the stationary probability onset / (onset + end), then a fault starting with ``onset`` and ending
    with ``end`` per slot (a vectorized loop over slots, once per episode)."""
    n_slots, n = shape
    out = np.zeros(shape, dtype=bool)
    if onset == 0.0 or n == 0:
        return out
    u = rng.random(shape)
    state = u[0] < onset / (onset + end)
    out[0] = state
    for t in range(1, n_slots):
        state = np.where(state, u[t] >= end, u[t] < onset)
        out[t] = state
    return out


def draw_faults(cfg: FaultConfig, plan: ContactPlan, seed: int) -> EpisodeFaults:
    """The faults of the episode whose missions are drawn with ``seed``."""
    rng = np.random.default_rng([int(seed), FAULT_STREAM])
    t_slots, slot_s, scale = plan.n_slots, plan.slot_s, cfg.intensity

    def outages(outage: OutageConfig, n: int) -> np.ndarray:
        onset, end = onset_and_end(outage.mean_down_min * 60.0, outage.mean_up_h * 3600.0, slot_s, scale)
        return two_state(rng, (t_slots, n), onset, end)

    kind = plan.topology.edge_kind.cpu().numpy()
    link_down = np.zeros((t_slots, kind.shape[0]), dtype=bool)
    is_idl = kind == IDL_KIND
    link_down[:, ~is_idl] = outages(cfg.isl, int((~is_idl).sum()))
    link_down[:, is_idl] = outages(cfg.idl, int(is_idl.sum()))
    station_down = outages(cfg.station, plan.n_stations)
    safe_mode = outages(cfg.safe_mode, plan.n_sats)
    onset, end = onset_and_end(cfg.rain.mean_rain_min * 60.0, cfg.rain.mean_clear_h * 3600.0, slot_s, scale)
    rain = two_state(rng, (t_slots, plan.n_stations), onset, end)
    device = plan.link_feasible.device
    return EpisodeFaults(
        *(torch.from_numpy(x).to(device) for x in (link_down, station_down, safe_mode, rain))
    )


def realize(plan: ContactPlan, faults: EpisodeFaults, rain_factor: float) -> LinkTables:
    """The link tables of the realized plans ([B, T, ...] for faults stacked over a batch): a link is up when
    it is feasible, not down and neither end in safe mode; an SGL when it is visible, its station up and its
    satellite not in safe mode, at its rate times ``rain_factor`` while its station is in rain."""
    up = ~faults.safe_mode  # [..., T, N]
    ends = plan.topology.edges
    link_ok = plan.link_feasible & ~faults.link_down & up[..., ends[:, 0]] & up[..., ends[:, 1]]
    link_rate = torch.where(link_ok, plan.link_rate_mbps, 0.0)
    visible = plan.sgl_visible & ~faults.station_down[..., None, :] & up[..., None]
    fade = torch.where(faults.rain, rain_factor, 1.0).to(plan.sgl_rate_mbps.dtype)
    sgl_rate = torch.where(visible, plan.sgl_rate_mbps * fade[..., None, :], 0.0)
    return link_tables(plan.topology, visible, plan.elevation_deg, sgl_rate, link_ok, link_rate)
