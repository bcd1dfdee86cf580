"""What each scenario of a batch brings to its episode: its missions and its faults, drawn from the episode's
seed (or scripted by a test or a replay), and the batch's missions in the padded layout the step reads."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDict

from hicms.env import dynamics
from hicms.env.faults import EpisodeFaults, draw_faults
from hicms.env.tables import StaticTables
from hicms.missions import MissionClass, draw_missions, order_pool
from hicms.network.contact_plan import ContactPlan


@dataclass
class MissionBatch:
    """A batch's missions as the step reads them."""

    pool: TensorDict  # [B, M] origin, cls, created, deadline, serving rank ``key``; padded with created = T
    slot_ptr: torch.Tensor  # [B, T + 1] the pool column where each slot's arrivals start
    arrivals: Any  # dynamics.arrival_table
    max_alive: int  # the most missions alive at once in any scenario (+ 1): the mission buffer's width
    max_new: int  # the most missions any scenario creates in one slot
    key_span: int  # serving ranks lie in [0, key_span)


def stack_pools(
    pools: list[dict[str, torch.Tensor]], tables: StaticTables, device: torch.device
) -> MissionBatch:
    """Pad the per-scenario pools into [B, M] tensors, with slot start pointers and buffer bounds."""
    t_slots = tables.n_slots
    sizes = [len(p["origin"]) for p in pools]
    width = max(max(sizes), 1)
    fields = {}
    for name, fill in (("origin", 0), ("cls", 0), ("deadline", 0), ("key", 0), ("created", t_slots)):
        rows = [
            torch.cat((p[name], torch.full((width - len(p[name]),), fill, dtype=torch.long))) for p in pools
        ]
        fields[name] = torch.stack(rows)
    created = fields["created"]
    slot_ptr = torch.searchsorted(created, torch.arange(t_slots + 1).expand(len(sizes), -1).contiguous())
    per_slot = slot_ptr[:, 1:] - slot_ptr[:, :-1]
    horizon = t_slots + tables.max_survival + 2
    alive = torch.zeros(len(sizes), horizon, dtype=torch.long)
    real = created < t_slots
    alive.scatter_add_(1, created.clamp(max=horizon - 1), real.long())
    alive.scatter_add_(1, fields["deadline"].clamp(max=horizon - 1), -real.long())
    max_new = max(int(per_slot.max()), 1)
    # serving keys become ranks within each scenario's pool (ties by pool position): unique and < M,
    # which lets the step pack (scenario, satellite, rank) into one small sort key
    padded = torch.where(created < t_slots, fields["key"], torch.iinfo(torch.long).max)
    order = torch.argsort(padded, dim=1, stable=True)
    fields["key"] = torch.empty_like(order).scatter_(1, order, torch.arange(width).expand_as(order))
    pool = TensorDict(fields, batch_size=[len(sizes)]).to(device)
    slot_ptr = slot_ptr.to(device)
    return MissionBatch(
        pool=pool,
        slot_ptr=slot_ptr,
        arrivals=dynamics.arrival_table(pool, slot_ptr, max_new, tables),
        max_alive=int(alive.cumsum(1).max()) + 1,
        max_new=max_new,
        key_span=width,
    )


class EpisodeDraws:
    """Each batch entry's episode seed and what it draws: the missions of the domains' loads and, under
    ``faults``, the episode's faults, each from its own seeded stream, so that every algorithm meets the same
    missions and faults on the same draws; a reset redraws the entries it resets and moves their seeds on
    by the batch size."""

    def __init__(
        self,
        batch: int,
        plan: ContactPlan,
        classes: list[MissionClass],
        sat_counts: list[int],
        exact_generation: bool,
        faults: Any,
        device: torch.device,
    ):
        self.batch, self.plan, self.classes = batch, plan, classes
        self.sat_counts, self.exact_generation = sat_counts, exact_generation
        self.configured_faults = faults  # a FaultConfig, or None: the plan happens as planned
        self.device = device
        self.seeds = torch.arange(batch, dtype=torch.long)  # the seeds the next reset draws from
        self.pools: list[dict[str, torch.Tensor] | None] = [None] * batch
        self.faults: list[EpisodeFaults | None] = [None] * batch
        self._scripted: list[dict[str, torch.Tensor]] | None = None
        self._scripted_faults: list[EpisodeFaults] | None = None

    def set_seed(self, seed: int | None) -> None:
        base = 0 if seed is None else int(seed)
        self.seeds = base + torch.arange(self.batch, dtype=torch.long)

    @property
    def episode_seeds(self) -> torch.Tensor:
        """Seeds of the episodes drawn at the last reset."""
        return self.seeds - self.batch

    @property
    def next_seeds(self) -> torch.Tensor:
        """Seeds of the episodes the next reset draws."""
        return self.seeds.clone()

    def restore(self, seeds: torch.Tensor) -> None:
        """Make the next reset redraw the episodes that ``seeds`` drew."""
        self.seeds = seeds.clone().long()

    @property
    def may_fault(self) -> bool:
        return self.configured_faults is not None or self._scripted_faults is not None

    def script_missions(self, missions: list[dict[str, Any]] | None) -> None:
        if missions is not None and len(missions) != self.batch:
            raise ValueError(
                f"script_missions needs one mission set per batch entry: got {len(missions)} for "
                f"batch_size={self.batch}"
            )
        self._scripted = (
            None
            if missions is None
            else [
                order_pool(
                    m["created"], m["origin"], m["cls"], self.classes, self.plan.n_slots, self.plan.n_sats
                )
                for m in missions
            ]
        )

    def script_faults(self, faults: list[EpisodeFaults] | None) -> None:
        if faults is not None:
            if len(faults) != self.batch:
                raise ValueError(
                    f"script_faults needs one fault set per batch entry: got {len(faults)} for "
                    f"batch_size={self.batch}"
                )
            plan = self.plan
            want = {
                "link_down": (plan.n_slots, plan.topology.edges.shape[0]),
                "station_down": (plan.n_slots, plan.n_stations),
                "safe_mode": (plan.n_slots, plan.n_sats),
                "rain": (plan.n_slots, plan.n_stations),
            }
            for b, episode in enumerate(faults):
                for name, shape in want.items():
                    got = tuple(getattr(episode, name).shape)
                    if got != shape:
                        raise ValueError(
                            f"script_faults: entry {b}'s {name} has shape {got}; expected {shape}"
                        )
            faults = [
                EpisodeFaults(*(getattr(e, name).to(self.device).bool() for name in want)) for e in faults
            ]
        self._scripted_faults = faults

    def redraw(self, rows: list[int]) -> None:
        """Draw the next episode of each of ``rows``."""
        for b in rows:
            self.pools[b] = self._missions(b)
            if self._scripted_faults is not None:
                self.faults[b] = self._scripted_faults[b]
            elif self.configured_faults is not None:
                self.faults[b] = draw_faults(self.configured_faults, self.plan, int(self.seeds[b]))
            self.seeds[b] += self.batch

    def _missions(self, b: int) -> dict[str, torch.Tensor]:
        if self._scripted is not None:
            return self._scripted[b]
        offsets = [sum(self.sat_counts[:i]) for i in range(len(self.sat_counts))]
        gen = torch.Generator().manual_seed(int(self.seeds[b]))
        return draw_missions(
            self.classes, offsets, self.sat_counts, self.plan.n_slots, self.exact_generation, gen
        )
