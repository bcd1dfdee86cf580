"""Hand-made contact plans for hand-computed environment tests (helpers, not tests).

Every tiny scenario has three satellites and one station:

- satellite 0: domain D1, cross-domain (CS);
- satellite 1: domain D1, non-cross-domain (NCS);
- satellite 2: domain D2, cross-domain (CS).

Links: one ISL 0-1 (relay slot 1 of both satellites, flat choice 2) and one IDL 0-2 (the single auxiliary
slot, flat choice 5). Flat choices per satellite: 0 downlink, 1..4 ISL slots, 5 the IDL, 6 hold; BMS indices:
0 downlink, 1..4 ISLs, 5 hold. Each per-slot quantity (visibility, rates, elevation, sunlight, link
feasibility) is given per slot, so a test reads its whole world from its arguments.
"""

from __future__ import annotations

import dataclasses
from datetime import UTC, datetime
from functools import lru_cache
from typing import Any

import pytest
import torch
from tensordict import TensorDictBase

from hicms.config import (
    DomainConfig,
    EnvSetup,
    MissionConfig,
    StationConfig,
    base_constellation,
    compose,
    env_setup,
)
from hicms.env import CmsEnv
from hicms.network.contact_plan import ContactPlan, FlownDomain
from hicms.network.topology import Topology

N_SATS = 3
ISL_EDGE, IDL_EDGE = 0, 1
DOWN, ISL, IDL, HOLD = 0, 2, 5, 6  # flat choices of the tiny topology (ISL 0-1 lives in relay slot 1)
BMS_HOLD = 5


@pytest.fixture(autouse=True, scope="module")
def one_intra_op_thread():
    """Import into a test module to run it on one intra-op thread: on a busy 2-core machine each small
    advanced-indexing op pays milliseconds of thread wake-up with two (the env's tensors are tiny here)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@dataclasses.dataclass(frozen=True)
class TinyDomain:
    """One domain's mission class (what the plan's DomainConfig carries)."""

    mission_type: str = "CM"
    volume_gbit: float = 1.0
    survival_slots: int = 10
    common_total: int = 10  # only sets the burst share's base (scripted missions ignore totals)


def _per_slot_sat(value: Any, n_slots: int, dtype: torch.dtype) -> torch.Tensor:
    """A scalar, a [N] row, or a [T][N] table as a [T, N] tensor."""
    out = torch.as_tensor(value, dtype=dtype)
    if out.dim() < 2:
        out = out.expand(N_SATS) if out.dim() == 0 else out
        out = out.expand(n_slots, N_SATS)
    if out.shape != (n_slots, N_SATS):
        raise ValueError(f"expected a scalar, [{N_SATS}] or [{n_slots}, {N_SATS}], got {tuple(out.shape)}")
    return out.clone()


def _per_slot(value: Any, n_slots: int, dtype: torch.dtype) -> torch.Tensor:
    """A scalar or a [T] list as a [T] tensor."""
    out = torch.as_tensor(value, dtype=dtype)
    out = out.expand(n_slots) if out.dim() == 0 else out
    if out.shape != (n_slots,):
        raise ValueError(f"expected a scalar or [{n_slots}], got {tuple(out.shape)}")
    return out.clone()


def tiny_topology() -> Topology:
    """Satellites 0, 1 in D1 (0 is the CS), satellite 2 in D2; ISL 0-1 and IDL 0-2."""
    minus = -1
    relay_sat = torch.tensor(
        [[minus, 1, minus, minus, 2], [minus, 0, minus, minus, minus], [minus, minus, minus, minus, 0]]
    )
    relay_edge = torch.tensor(
        [
            [minus, ISL_EDGE, minus, minus, IDL_EDGE],
            [minus, ISL_EDGE, minus, minus, minus],
            [minus, minus, minus, minus, IDL_EDGE],
        ]
    )
    return Topology(
        sat_domain=torch.tensor([0, 0, 1]),
        sat_plane=torch.zeros(3, dtype=torch.long),
        sat_slot=torch.tensor([0, 1, 0]),
        sat_is_cs=torch.tensor([True, False, True]),
        edges=torch.tensor([[0, 1], [0, 2]]),
        edge_kind=torch.tensor([0, 2]),
        relay_sat=relay_sat,
        relay_edge=relay_edge,
        aux_domain=torch.tensor([[1], [0]]),
    )


@dataclasses.dataclass
class TinyPlan(ContactPlan):
    """A hand-built plan and the scenario domains (their mission loads) it was built for."""

    mission_domains: list[DomainConfig] = dataclasses.field(default_factory=list)


def tiny_plan(
    n_slots: int,
    *,
    visible: Any = False,
    sgl_rate_mbps: Any = 60.0,
    elevation_deg: Any = 45.0,
    sunlit_s: Any = 100.0,
    isl: Any = False,
    idl: Any = False,
    isl_rate_mbps: Any = 100.0,
    idl_rate_mbps: Any = 100.0,
    d1: TinyDomain = TinyDomain(),
    d2: TinyDomain = TinyDomain(mission_type="OM"),
    slot_s: float = 100.0,
) -> TinyPlan:
    """A ContactPlan built by hand: per-slot visibility/rates/elevation/sunlight per satellite, link states.

    ``visible``, ``sgl_rate_mbps``, ``elevation_deg``, ``sunlit_s``: scalar, [3] or [T][3];
    ``isl``, ``idl`` (feasible) and their rates: scalar or [T]. Rates where not visible/feasible are zeroed.
    """
    vis = _per_slot_sat(visible, n_slots, torch.bool)
    sgl = torch.where(vis, _per_slot_sat(sgl_rate_mbps, n_slots, torch.float32), 0.0)
    elev = torch.where(vis, _per_slot_sat(elevation_deg, n_slots, torch.float64), -30.0)
    feasible = torch.stack((_per_slot(isl, n_slots, torch.bool), _per_slot(idl, n_slots, torch.bool)), -1)
    rates = torch.stack(
        (_per_slot(isl_rate_mbps, n_slots, torch.float32), _per_slot(idl_rate_mbps, n_slots, torch.float32)),
        -1,
    )
    domains = [
        DomainConfig(
            name=name,
            mission_type=d.mission_type,
            constellation=base_constellation(planes=1, sats_per_plane=count, altitude_km=700.0),
            missions=MissionConfig(
                common_total=d.common_total, volume_gbit=d.volume_gbit, survival_slots=d.survival_slots
            ),
            resembles="",
            source_note="",
        )
        for name, d, count in (("D1", d1, 2), ("D2", d2, 1))
    ]
    zeros3 = torch.zeros(n_slots, N_SATS, 3, dtype=torch.float64)
    return TinyPlan(
        epoch=datetime(2022, 10, 15, 4, tzinfo=UTC),
        slot_s=slot_s,
        n_slots=n_slots,
        elevation_mask_deg=10.0,
        los_margin_km=80.0,
        domain_names=["D1", "D2"],
        domains=[FlownDomain(d.name, d.mission_type, d.constellation) for d in domains],
        mission_domains=domains,
        domain_propagators=["kepler", "kepler"],
        sat_tle=[""] * N_SATS,
        stations=[StationConfig(name="G0", latitude_deg=0.0, longitude_deg=0.0, altitude_m=0.0, source="")],
        topology=tiny_topology(),
        sat_elements=torch.zeros(N_SATS, 6, dtype=torch.float64),
        sat_pos_eci_km=zeros3,
        sat_pos_ecef_km=zeros3.clone(),
        station_ecef_km=torch.zeros(1, 3, dtype=torch.float64),
        elevation_deg=elev[..., None],
        sgl_visible=vis[..., None],
        sgl_rate_mbps=sgl[..., None],
        sunlit_s=_per_slot_sat(sunlit_s, n_slots, torch.float64),
        link_range_km=torch.full((n_slots, 2), 1000.0, dtype=torch.float64),
        link_feasible=feasible,
        link_rate_mbps=torch.where(feasible, rates, 0.0),
    )


@lru_cache(maxsize=4)
def _base_setup(mode: str) -> EnvSetup:
    return env_setup(compose([f"mode={mode}"]))


def tiny_setup(
    mode: str = "common",
    structure: str = "flat",
    batch_size: int = 1,
    check_actions: bool = True,
    reward_scale_gbit: float = 6.0,
    burst: dict | None = None,
    relay_credit: str = "unconditional",
    tms_aux_when: str = "always",
    observation: str = "paper",
    **resources: float,
) -> EnvSetup:
    """The project defaults (P_o 5 W, P_tx 20 W, P_sr 10 W, P_h 20 W, eta 0.75, ...) with edits."""
    base = _base_setup(mode)
    env = dataclasses.replace(
        base.env,
        batch_size=batch_size,
        action_structure=structure,
        check_actions=check_actions,
        reward_scale_gbit=reward_scale_gbit,
        relay_credit=relay_credit,
        tms_aux_when=tms_aux_when,
        observation=observation,
    )
    mode_cfg = dataclasses.replace(base.mode, burst=dataclasses.replace(base.mode.burst, **(burst or {})))
    return dataclasses.replace(
        base, env=env, mode=mode_cfg, resources=dataclasses.replace(base.resources, **resources)
    )


def tiny_env(
    plan: ContactPlan,
    missions: list[dict[str, list[int]]] | dict[str, list[int]],
    antennas_per_station: int | None = None,
    **setup: Any,
) -> tuple[CmsEnv, TensorDictBase]:
    """An env over ``plan`` with scripted missions (one dict, or one per batch entry), already reset."""
    missions = [missions] if isinstance(missions, dict) else missions
    env = CmsEnv(
        plan,
        tiny_setup(batch_size=len(missions), **setup),
        antennas_per_station=antennas_per_station,
        domains=plan.mission_domains,
    )
    env.script_missions(missions)
    return env, env.reset()


def class_index(env: CmsEnv, domain: int, burst: bool = False) -> int:
    """Index into ``env.classes`` of a domain's common (or burst) missions."""
    return next(i for i, c in enumerate(env.classes) if c.domain == domain and c.burst == burst)


def missions(*entries: tuple[int, int, int, int]) -> dict[str, list[int]]:
    """Scripted missions from (count, created slot, origin satellite, class) entries."""
    out: dict[str, list[int]] = {"created": [], "origin": [], "cls": []}
    for count, created, origin, cls in entries:
        out["created"] += [created] * count
        out["origin"] += [origin] * count
        out["cls"] += [cls] * count
    return out


def set_actions(env: CmsEnv, td: TensorDictBase, choices: list[int] | list[list[int]]) -> TensorDictBase:
    """Write the group actions that realise flat per-satellite ``choices`` ([N] or [B][N]) into ``td``.

    For the hierarchical structure an IDL or hold choice goes to the TMS stage and the BMS stage takes its
    first feasible action (its choice is ignored, but it must be a legal one).
    """
    choice = torch.as_tensor(choices, dtype=torch.long)
    choice = choice.expand(env.batch_size[0], -1) if choice.dim() == 1 else choice
    hold = env.n_relays + 1
    for g, idx in env.group_index.items():
        c = choice[:, idx]
        if g == "cs" and env.structure == "flat":
            td[g, "action"] = c
            continue
        bms = torch.where(c == hold, BMS_HOLD, c)
        if g == "cs" and env.structure == "hierarchical":
            own = c <= 4
            td[g, "tms_action"] = torch.where(own, 0, torch.where(c == hold, env.n_aux + 1, c - 4))
            first_legal = td[g, "action_mask"].long().argmax(-1)
            bms = torch.where(own, bms, first_legal)
        td[g, "action"] = bms
    return td


def advance(env: CmsEnv, td: TensorDictBase, choices: list[int] | list[list[int]]) -> TensorDictBase:
    """One slot under flat per-satellite choices; returns the ``next`` tensordict (the new root)."""
    return env.step(set_actions(env, td, choices))["next"]


def stored_gbit(env: CmsEnv, b: int = 0) -> list[float]:
    """Stored volume per satellite, summed from the live mission buffer and the class volumes."""
    out = [0.0] * N_SATS
    state = env.state
    for holder, cls in zip(state["holder"][b].tolist(), state["cls"][b].tolist(), strict=True):
        if holder < env.plan.n_sats:  # N marks a free entry
            out[holder] += env.classes[cls].volume_gbit
    return out


def held(env: CmsEnv, b: int = 0) -> list[tuple[int, int, int, int]]:
    """The stored missions as sorted (holder, origin, class, deadline) tuples."""
    state = env.state
    rows = zip(*(state[k][b].tolist() for k in ("holder", "origin", "cls", "deadline")), strict=True)
    return sorted(r for r in rows if r[0] < env.plan.n_sats)


def battery_j(env: CmsEnv, b: int = 0) -> list[float]:
    return env.state["battery_j"][b].tolist()


def rewards(env: CmsEnv, td: TensorDictBase, b: int = 0) -> list[float]:
    """Per-satellite reward of the slot just stepped, gathered from both groups."""
    out = [0.0] * N_SATS
    for g, idx in env.group_index.items():
        for i, r in zip(idx.tolist(), td[g, "reward"][b, :, 0].tolist(), strict=True):
            out[i] = r
    return out


def deferred_credit(env: CmsEnv, td: TensorDictBase, b: int = 0) -> list[list[float]]:
    """Per satellite, the relay credit the slot just stepped paid to its decisions of 1..L slots before
    (``env.relay_credit=store_forward``)."""
    out: list[list[float]] = [[] for _ in range(N_SATS)]
    for g, idx in env.group_index.items():
        for i, lags in zip(idx.tolist(), td[g, "deferred_credit"][b].tolist(), strict=True):
            out[i] = lags
    return out


def metric(td: TensorDictBase, name: str, b: int = 0) -> Any:
    value = td["metrics", name][b]
    return value.tolist()
