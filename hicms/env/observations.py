"""What the agents observe (docs/model.md, "State, actions and rewards"): every satellite's features (the
paper's B~, E~, Ce~ and Rs~, and beyond the paper the next station contact, in the plan or with a station up
now) and each group's joint states read from them. The masks are the env's (they follow its links, which faults change)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from hicms.env import structures
from hicms.env.tables import StaticTables


class Observer:
    """The index tables that read every group's joint states from the satellites' features, built once per
    env from the topology, so that each joint state is one index_select in its final layout."""

    def __init__(
        self,
        relay_sat: torch.Tensor,
        group_index: dict[str, torch.Tensor],
        structure: str,
        features: tuple[str, ...],
        tms_state: str,
    ):
        self.features = features
        self.tms_state = tms_state
        self.group_index = group_index
        n = relay_sat.shape[0]
        self.n_sats = n
        entity = torch.cat(
            (torch.arange(n, device=relay_sat.device)[:, None], torch.where(relay_sat >= 0, relay_sat, n)), 1
        )
        feature = torch.arange(len(features), device=relay_sat.device)[:, None] * (n + 1)
        self.index: dict[tuple[str, str], torch.Tensor] = {}
        self.tms_groups: tuple[str, ...] = ("cs",) if structure == "hierarchical" else ()
        for g, idx in group_index.items():
            if g == "cs" and structure == "flat":
                ent = entity[idx]
            else:
                ent = entity[idx, : structures.OWN_DOMAIN_CHOICES]
            self.index[(g, "observation")] = (feature[None] + ent[:, None, :]).flatten()  # [n, F, E]
            if g in self.tms_groups:
                # the TMS sees its own domain as the mean over the CS and its present ISL relays, then its IDLs
                aux = entity[idx, None, structures.OWN_DOMAIN_CHOICES :]
                self.index[(g, "aux")] = (feature[None] + aux).flatten()
                isls = relay_sat[idx, : structures.OWN_DOMAIN_CHOICES - 1]
                self.mean_count = 1.0 + (isls >= 0).sum(1).float()[:, None]  # [n, 1]

    def feature_table(
        self,
        state: TensorDictBase,
        tables: StaticTables,
        sgl_mean_rate_mbps: torch.Tensor,
        station_up: torch.Tensor | None = None,
        slots_to_delivery: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Per-satellite (B~, E~, Ce~, Rs~), normalised and clipped to [0, 2] (docs/model.md), feature-major
        [B, F, N + 1] with a zero column N for absent relays, each feature written in place into its row;
        ``sgl_mean_rate_mbps`` [B, N] is the slot's (the realized one under faults). Under
        ``env.observation=lookahead`` a fifth row holds the slots to the next station contact in the plan, in
        units of the longest survival (as Rs~); under ``station_state`` the slots to the plan's next contact
        with a station that is up in this slot (``station_up`` [B, G]; None: every station), as if a station
        down now stayed down; under ``route`` ``slots_to_delivery`` [B, N], the env's (CGR's routes)."""
        n = self.n_sats
        t = state["t"].clamp(max=tables.n_slots - 1)
        table = torch.zeros(state.batch_size[0], len(self.features), n + 1, device=t.device)
        count = state["stored_count"]
        torch.div(state["stored_gbit"].float(), tables.storage_max, out=table[:, 0, :n])
        torch.div(state["battery_j"], tables.battery_min + tables.nominal_j, out=table[:, 1, :n])
        torch.div(sgl_mean_rate_mbps, tables.sgl_ref_rate_mbps, out=table[:, 2, :n])
        mean_remaining = (state["deadline_sum"] - state["t"][:, None] * count) / count.clamp_min(1)
        torch.div(mean_remaining, tables.max_survival, out=table[:, 3, :n])
        if self.features == structures.LOOKAHEAD_FEATURES:
            torch.div(tables.slots_to_contact[t], tables.max_survival, out=table[:, 4, :n])
        elif self.features == structures.STATION_STATE_FEATURES:
            to_station = tables.slots_to_station[t]  # [B, N, G]
            if station_up is not None:
                to_station = to_station.masked_fill(~station_up[:, None, :], tables.n_slots)
            torch.div(to_station.amin(-1), tables.max_survival, out=table[:, 4, :n])
        elif self.features == structures.ROUTE_FEATURES:
            torch.div(slots_to_delivery, tables.max_survival, out=table[:, 4, :n])
        return table.clamp_(0.0, 2.0)

    def joint_states(self, table: torch.Tensor) -> dict[str, dict[str, torch.Tensor]]:
        """Each group's joint states [B, n, F, E] from a feature table [B, F, N + 1]: its BMS observation,
        and for the hierarchical CSs the TMS's (the mean of the BMS joint state, after the CS's own state
        under ``env.tms_state=own_and_mean``, then the IDL partners)."""
        b_size, f = table.shape[0], len(self.features)
        flat = table.view(b_size, -1)  # [B, F x (N + 1)]
        out = {}
        for g, idx in self.group_index.items():
            n_g = len(idx)
            obs = flat.index_select(1, self.index[(g, "observation")]).view(b_size, n_g, f, -1)
            out[g] = {"observation": obs}
            if g in self.tms_groups:
                mean = obs.sum(-1, keepdim=True) / self.mean_count[None, :, :, None]
                aux = flat.index_select(1, self.index[(g, "aux")]).view(b_size, n_g, f, -1)
                parts = (obs[..., :1], mean, aux) if self.tms_state == "own_and_mean" else (mean, aux)
                out[g]["tms_observation"] = torch.cat(parts, -1)
        return out
