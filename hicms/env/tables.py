"""Static per-slot tables the step reads: each satellite's link choices, their feasibility and rates, harvest."""

from __future__ import annotations

from dataclasses import dataclass

import torch

from hicms.config import EnvSetup
from hicms.missions import MissionClass
from hicms.network.contact_plan import ContactPlan


@dataclass
class StaticTables:
    """Choice c of satellite n: 0 downlink, 1..L relays (4 ISLs then one IDL per auxiliary slot), L+1 hold."""

    n_slots: int
    slot_s: float
    n_relays: int  # L = 4 + A
    sat_domain: torch.Tensor  # [N]
    is_cs: torch.Tensor  # [N] bool
    cs_index: torch.Tensor  # [n_cs] global indices
    ncs_index: torch.Tensor  # [n_ncs]
    choice_target: torch.Tensor  # [N, L+2] receiving satellite of each choice, -1 for downlink/hold/absent
    feasible: torch.Tensor  # [T, N, L+2] bool, the hold column False (decided per structure)
    rate_mbps: torch.Tensor  # [T, N, L+2], 0 where infeasible
    best_station: torch.Tensor  # [T, N] station of the highest elevation, -1 if none visible
    best_elevation: torch.Tensor  # [T, N]
    sgl_mean_rate_mbps: torch.Tensor  # [T, N] mean rate over visible stations (the paper's Ce~)
    # [T, N] slots from t to the satellite's next slot with a station in view in the plan (0: in view at t);
    # T where none follows (env.observation=lookahead)
    slots_to_contact: torch.Tensor
    # [T, N, G] likewise per station, int16 below 2**15 slots (env.observation=station_state; None otherwise)
    slots_to_station: torch.Tensor | None
    harvest_j: torch.Tensor  # [T, N] P_h * min(tau, sunlit seconds)
    storage_max: torch.Tensor  # [N] Gbit
    battery_max: torch.Tensor  # [N] J
    battery_min: torch.Tensor  # [N] J, (1 - eta) E_max
    nominal_j: float  # E_o = P_o tau
    sgl_tx_w: float
    isl_tx_w: float
    rx_w: float
    sgl_ref_rate_mbps: float
    class_volume: torch.Tensor  # [C] Gbit
    class_burst: torch.Tensor  # [C] bool
    class_domain: torch.Tensor  # [C]
    max_survival: int
    domain_is_cm: torch.Tensor  # [K] bool


@dataclass
class LinkTables:
    """What the step reads of a contact plan's links, per slot: [T, ...] for the plan, [B, T, ...] for the
    episodes of a batch under faults (each its realized plan, ``hicms.env.faults``)."""

    feasible: torch.Tensor  # [..., T, N, L+2] bool, the hold column False
    rate_mbps: torch.Tensor  # [..., T, N, L+2] float32, 0 where infeasible
    best_station: torch.Tensor  # [..., T, N] long, -1 if none visible
    best_elevation: torch.Tensor  # [..., T, N] float32
    sgl_mean_rate_mbps: torch.Tensor  # [..., T, N] float32


def at_slot(table: torch.Tensor, t: torch.Tensor, per_scenario: bool) -> torch.Tensor:
    """[B, ...]: each scenario's rows of its slot t [B] in a per-slot table, the plan's [T, ...] or, with
    ``per_scenario``, each scenario's own [B, T, ...]."""
    if per_scenario:
        return table[torch.arange(t.shape[0], device=t.device), t]
    return table[t]


def link_tables(
    topo,
    sgl_visible: torch.Tensor,
    elevation_deg: torch.Tensor,
    sgl_rate_mbps: torch.Tensor,
    link_feasible: torch.Tensor,
    link_rate_mbps: torch.Tensor,
) -> LinkTables:
    """Each satellite's choices (0 downlink to the highest visible station, 1..L relays, L + 1 hold) from the
    plan's per-slot SGLs [..., T, N, G] and links [..., T, E]; any leading dims (a batch of realized plans)."""
    absent = topo.relay_edge < 0
    edge = topo.relay_edge.clamp_min(0)
    relay_feasible = link_feasible[..., edge] & ~absent  # [..., T, N, L]
    relay_rate = torch.where(relay_feasible, link_rate_mbps[..., edge], 0.0)

    elev = torch.where(sgl_visible, elevation_deg, -torch.inf)
    best_elev, best_station = elev.max(-1)
    any_visible = sgl_visible.any(-1)
    best_station = torch.where(any_visible, best_station, -1)
    down_rate = torch.where(
        any_visible, sgl_rate_mbps.gather(-1, best_station.clamp_min(0)[..., None])[..., 0], 0.0
    )
    mean_rate = sgl_rate_mbps.sum(-1) / sgl_visible.sum(-1).clamp_min(1)

    hold = torch.zeros_like(any_visible[..., None])
    feasible = torch.cat((any_visible[..., None], relay_feasible, hold), -1)
    rate = torch.cat((down_rate[..., None].float(), relay_rate.float(), hold.float()), -1)
    return LinkTables(feasible, rate, best_station, best_elev.float(), mean_rate.float())


def slots_to_next(visible: torch.Tensor) -> torch.Tensor:
    """[T, ...] long: for each slot t and column, the slots from t to the first slot t' >= t where ``visible``
    [T, ...] holds, or T where none does (a reversed running minimum of the visible slots' indices)."""
    slots = visible.shape[0]
    index = torch.arange(slots, device=visible.device).view(-1, *[1] * (visible.dim() - 1))
    at = torch.where(visible, index, 2 * slots)
    following = at.flip(0).cummin(0).values.flip(0)
    return torch.where(following < 2 * slots, following - index, slots)


def build_tables(
    plan: ContactPlan,
    setup: EnvSetup,
    classes: list[MissionClass],
    sgl_ref_rate_mbps: float,
    device: torch.device,
) -> StaticTables:
    topo = plan.topology
    res = setup.resources
    n_sats, t_slots = plan.n_sats, plan.n_slots
    n_relays = topo.relay_sat.shape[1]
    links = link_tables(
        topo,
        plan.sgl_visible,
        plan.elevation_deg,
        plan.sgl_rate_mbps,
        plan.link_feasible,
        plan.link_rate_mbps,
    )
    minus = torch.full((n_sats, 1), -1, dtype=torch.long, device=topo.relay_sat.device)
    target = torch.cat((minus, topo.relay_sat, minus), -1)

    is_cs = topo.sat_is_cs
    storage_max = torch.where(is_cs, res.cs_storage_gbit, res.ncs_storage_gbit).float()
    battery_max = torch.where(is_cs, res.cs_battery_kj, res.ncs_battery_kj).double() * 1e3
    harvest = res.harvest_power_w * plan.sunlit_s.clamp(max=plan.slot_s)
    cm = torch.tensor([d.mission_type == "CM" for d in plan.domains])
    out = StaticTables(
        n_slots=t_slots,
        slot_s=plan.slot_s,
        n_relays=n_relays,
        sat_domain=topo.sat_domain,
        is_cs=is_cs,
        cs_index=torch.nonzero(is_cs).squeeze(-1),
        ncs_index=torch.nonzero(~is_cs).squeeze(-1),
        choice_target=target,
        feasible=links.feasible,
        rate_mbps=links.rate_mbps,
        best_station=links.best_station,
        best_elevation=links.best_elevation,
        sgl_mean_rate_mbps=links.sgl_mean_rate_mbps,
        slots_to_contact=slots_to_next(links.feasible[..., 0]),
        slots_to_station=(
            slots_to_next(plan.sgl_visible).to(torch.int16 if t_slots < 2**15 else torch.int32)
            if setup.env.observation == "station_state"
            else None
        ),
        harvest_j=harvest.double(),
        storage_max=storage_max,
        battery_max=battery_max,
        battery_min=(1.0 - res.depth_of_discharge) * battery_max,
        nominal_j=res.nominal_power_w * plan.slot_s,
        sgl_tx_w=res.sgl_tx_power_w,
        isl_tx_w=res.isl_tx_power_w,
        rx_w=res.rx_power_w,
        sgl_ref_rate_mbps=sgl_ref_rate_mbps,
        class_volume=torch.tensor([c.volume_gbit for c in classes], dtype=torch.float32),
        class_burst=torch.tensor([c.burst for c in classes]),
        class_domain=torch.tensor([c.domain for c in classes]),
        max_survival=max(c.survival_slots for c in classes),
        domain_is_cm=cm,
    )
    for name, value in out.__dict__.items():
        if isinstance(value, torch.Tensor):
            setattr(out, name, value.to(device))
    return out
