"""Missions: the priority model (eq. priority) and seeded draws of an episode's common and burst missions.

An episode's missions are exogenous, so they are drawn whole at reset: a pool sorted by creation slot, then
origin satellite, then serving order, from which each slot's arrivals are one contiguous range.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from hicms.config import (
    MISSION_TYPES,
    BurstConfig,
    ConfigError,
    DomainConfig,
    MissionGenConfig,
    PriorityConfig,
)

# what an episode counts of its missions (generated = completed + expired + dropped + stored at its end):
# the per-episode fields of an evaluation
EPISODE_FIELDS = ("generated", "completed", "completed_common", "completed_burst", "expired", "dropped")


def attribute_weights(order: list[str]) -> dict[str, float]:
    """W_f from 0-1 pairwise scoring: I_xy = 1 if x ranks above y, 0.5 for x = y, 0 otherwise."""
    n = len(order)
    scores = {
        name: sum(1.0 if i < j else 0.5 if i == j else 0.0 for j in range(n)) for i, name in enumerate(order)
    }
    total = sum(scores.values())
    return {name: s / total for name, s in scores.items()}


def mission_priorities(cfg: PriorityConfig) -> dict[str, float]:
    """P(M) = sum_f W_f V_f for each mission type (eq. priority)."""
    weights = attribute_weights(cfg.attribute_order)
    return {kind: sum(weights[f] * cfg.values[kind][f] for f in weights) for kind in MISSION_TYPES}


@dataclass(frozen=True)
class MissionClass:
    """One class of missions: a domain's common missions or burst CMs."""

    domain: int
    volume_gbit: float
    survival_slots: int
    priority: float
    burst: bool
    rate_per_sat_slot: float
    total: int  # the exact total, used by generation="exact"


def mission_classes(
    domains: list[DomainConfig], n_slots: int, gen: MissionGenConfig, burst: BurstConfig
) -> list[MissionClass]:
    """Common missions per domain and, in Mode 2, burst CMs (docs/model.md, "Missions"). Burst CMs replace common ones,
    so Mode 2 keeps Mode 1's total; only ``burst.rate_on_top`` adds an explicit rate's burst CMs on top of the
    common CMs that ``burst.share`` leaves, so the total grows with the rate (the burst-rate figure's reading,
    docs/model.md). Without a rate the share's bursts are the rate's, and the two readings agree."""
    priority = mission_priorities(gen.priority)
    classes = []
    for k, dom in enumerate(domains):
        n_sats = dom.constellation.n_sats
        total = dom.missions.common_total
        burst_total = replaced = 0.0  # burst CMs, and the common CMs they take the place of
        if burst.enabled and dom.mission_type == "CM":
            burst_total = replaced = burst.share * total
            if burst.rate_per_sat_slot is not None:
                burst_total = burst.rate_per_sat_slot * n_sats * n_slots
                if not burst.rate_on_top:
                    replaced = burst_total
                    if burst_total > total:
                        raise ConfigError(
                            f"mode.burst.rate_per_sat_slot={burst.rate_per_sat_slot}: {burst_total:.0f} burst "
                            f"missions exceed domain {dom.name}'s {total} missions, and Mode 2 keeps Mode 1's "
                            "total (mode.burst.rate_on_top=true adds them on top instead)"
                        )
        common = total - replaced
        classes.append(
            MissionClass(
                k,
                dom.missions.volume_gbit,
                dom.missions.survival_slots,
                priority[dom.mission_type],
                False,
                common / (n_sats * n_slots),
                round(common),
            )
        )
        if burst_total > 0:
            classes.append(
                MissionClass(
                    k,
                    burst.volume_gbit,
                    burst.survival_slots,
                    0.0,
                    True,
                    burst_total / (n_sats * n_slots),
                    round(burst_total),
                )
            )
    return classes


def serving_rank(classes: list[MissionClass]) -> torch.Tensor:
    """Rank [C] of each class in serving order: burst first, then higher priority (0 serves first).

    Classes of equal (burst, priority) share a rank, so between them the deadline and then age decide.
    """
    levels = sorted({(not c.burst, -c.priority) for c in classes})
    return torch.tensor([levels.index((not c.burst, -c.priority)) for c in classes], dtype=torch.long)


def draw_missions(
    classes: list[MissionClass],
    sat_offset: list[int],
    sat_count: list[int],
    n_slots: int,
    exact: bool,
    generator: torch.Generator,
) -> dict[str, torch.Tensor]:
    """One episode's missions as 1-D tensors sorted by (created slot, origin, serving key); CPU."""
    created, origin, cls = [], [], []
    for c, mc in enumerate(classes):
        n = sat_count[mc.domain]
        cells = n_slots * n
        if exact:
            hits = torch.randint(cells, (mc.total,), generator=generator)
            counts = torch.bincount(hits, minlength=cells)
        else:
            rate = torch.full((cells,), mc.rate_per_sat_slot, dtype=torch.float64)
            counts = torch.poisson(rate, generator=generator).long()
        cell = torch.repeat_interleave(torch.arange(cells), counts)
        created.append(cell // n)
        origin.append(sat_offset[mc.domain] + cell % n)
        cls.append(torch.full_like(cell, c))
    return order_pool(torch.cat(created), torch.cat(origin), torch.cat(cls), classes, n_slots, sum(sat_count))


def order_pool(
    created: torch.Tensor,
    origin: torch.Tensor,
    cls: torch.Tensor,
    classes: list[MissionClass],
    n_slots: int,
    n_sats: int,
) -> dict[str, torch.Tensor]:
    """Deadlines and serving keys of given missions, sorted by (created slot, origin, serving key)."""
    created, origin, cls = (torch.as_tensor(x, dtype=torch.long) for x in (created, origin, cls))
    if created.numel() and (int(created.min()) < 0 or int(created.max()) >= n_slots):
        raise ValueError(f"mission created slots must lie in [0, {n_slots - 1}]")
    if origin.numel() and (int(origin.min()) < 0 or int(origin.max()) >= n_sats):
        raise ValueError(f"mission origins must lie in [0, {n_sats - 1}]")
    if cls.numel() and (int(cls.min()) < 0 or int(cls.max()) >= len(classes)):
        raise ValueError(f"mission classes must lie in [0, {len(classes) - 1}]")
    rank = serving_rank(classes)
    survival = torch.tensor([mc.survival_slots for mc in classes], dtype=torch.long)[cls]
    deadline = created + survival
    n_classes, horizon = len(classes), n_slots + max(mc.survival_slots for mc in classes) + 1
    # serving order within one holder: burst, priority, least remaining survival (deadline), oldest
    key = (rank[cls] * horizon + deadline) * (n_slots + 1) + created
    order = torch.argsort(
        (created * n_sats + origin) * (n_classes * horizon * (n_slots + 1)) + key, stable=True
    )
    return {
        "created": created[order],
        "origin": origin[order],
        "cls": cls[order],
        "deadline": deadline[order],
        "key": key[order],
    }
