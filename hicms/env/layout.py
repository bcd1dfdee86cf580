"""What ``CmsEnv`` emits and takes: its TorchRL specs and its decision stages, both from one ``EnvLayout``.

Agents are satellites in two groups, ``cs`` (cross-domain satellites) and ``ncs``; every entry follows TorchRL's
multi-agent layout: ``(group, "observation")`` [B, n, F, E] (feature type x entity: own state first, then the
relays), ``(group, "action_mask")``, ``(group, "action")``, ``(group, "reward")`` [B, n, 1], and for the
hierarchical structure ``("cs", "tms_observation")``, ``("cs", "tms_action_mask")``, ``("cs", "tms_action")``,
``("cs", "tms_reward")`` and ``("cs", "bms_active")`` (False where the TMS stage sent over an IDL, so the BMS
action had no effect). Under ``env.relay_credit=store_forward`` each group also has ``(group, "deferred_credit")``
[B, n, L]: the relay credit this slot's downlinks paid to the agent's relay decision of l = 1..L slots ago (in
reward units; the learner adds it to that decision's reward). Episode metrics are under ``"metrics"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torchrl.data import Binary, Bounded, Categorical, Composite, Unbounded

from hicms.env import structures

GROUPS = ("cs", "ncs")
COUNTERS = ("generated", "completed", "completed_common", "completed_burst", "expired", "dropped")
SLOT_COUNTERS = ("slot_generated", "slot_completed", "slot_expired", "slot_dropped")
DONE_KEYS = ("done", "terminated", "truncated")


@dataclass(frozen=True)
class EnvLayout:
    """The sizes that fix the env's entries: agents per group, the action structure and what it observes."""

    group_sizes: dict[str, int]
    structure: str  # env.action_structure
    n_aux: int  # IDL partners of a CS
    n_relays: int  # the links of a satellite's flat choice: downlink, 4 ISLs, the IDLs
    n_features: int  # feature types per entity (env.observation)
    tms_state: str  # env.tms_state
    n_domains: int
    credit_lags: int | None  # L of the deferred relay credit; None without it

    @property
    def hierarchical(self) -> bool:
        return self.structure == "hierarchical"

    def action_size(self, group: str) -> int:
        flat = self.n_relays + 2
        return flat if (group == "cs" and self.structure == "flat") else structures.BMS_ACTIONS

    def entities(self, group: str) -> int:
        own = structures.OWN_DOMAIN_CHOICES
        return own + self.n_aux if (group == "cs" and self.structure == "flat") else own

    @property
    def tms_entities(self) -> int:
        """TMS entities: [own state,] the mean of the BMS joint state, then one per IDL partner."""
        return (2 if self.tms_state == "own_and_mean" else 1) + self.n_aux

    def specs(self) -> dict[str, Composite]:
        """The unbatched observation, action, reward and done specs."""
        f = self.n_features
        obs, act, rew, done = {}, {}, {}, {}
        for g in GROUPS:
            n, size = self.group_sizes[g], self.action_size(g)
            entries = {
                "observation": Bounded(0.0, 2.0, (n, f, self.entities(g)), dtype=torch.float32),
                "action_mask": Binary(n=size, shape=(n, size), dtype=torch.bool),
            }
            actions = {"action": Categorical(size, shape=(n,), dtype=torch.long)}
            rewards = {"reward": Unbounded((n, 1), dtype=torch.float32)}
            if self.credit_lags is not None:
                rewards["deferred_credit"] = Unbounded((n, self.credit_lags), dtype=torch.float32)
            if g == "cs" and self.hierarchical:
                tms_size = self.n_aux + 2
                entries["tms_observation"] = Bounded(0.0, 2.0, (n, f, self.tms_entities), dtype=torch.float32)
                entries["tms_action_mask"] = Binary(n=tms_size, shape=(n, tms_size), dtype=torch.bool)
                entries["bms_active"] = Binary(n=1, shape=(n, 1), dtype=torch.bool)
                actions["tms_action"] = Categorical(tms_size, shape=(n,), dtype=torch.long)
                rewards["tms_reward"] = Unbounded((n, 1), dtype=torch.float32)
            obs[g] = Composite(entries, shape=(n,))
            act[g] = Composite(actions, shape=(n,))
            rew[g] = Composite(rewards, shape=(n,))
            done[g] = Composite(
                {key: Categorical(2, (n, 1), dtype=torch.bool) for key in DONE_KEYS}, shape=(n,)
            )
        k = self.n_domains
        count = lambda *shape: Unbounded(shape, dtype=torch.long)  # noqa: E731
        metrics = {name: count() for name in COUNTERS + SLOT_COUNTERS + ("stored",)}
        metrics.update(
            generated_by_origin=count(k),
            completed_by_origin=count(k),
            completed_by_deliverer=count(k),
            completed_matrix=count(k, k),
            mcr=Unbounded((), dtype=torch.float32),
            cm_share_by_deliverer=Unbounded((k,)),
            slot=count(),
        )
        obs["metrics"] = Composite(metrics)
        for key in DONE_KEYS:
            done[key] = Categorical(2, (1,), dtype=torch.bool)
        return {
            "observation": Composite(obs),
            "action": Composite(act),
            "reward": Composite(rew),
            "done": Composite(done),
        }

    def stages(self) -> list[structures.Stage]:
        """Decision stages in decision order: the CSs' TMS (hierarchical only), then each group's BMS."""
        out = []
        for g in GROUPS:
            n = self.group_sizes[g]
            # both stages of a CS made its relay decision, so both are paid its deferred credit
            credit = (g, "deferred_credit") if self.credit_lags is not None else None
            if g == "cs" and self.hierarchical:
                out.append(
                    structures.Stage(
                        g,
                        "tms",
                        n,
                        self.tms_entities,
                        self.n_aux + 2,
                        (g, "tms_observation"),
                        (g, "tms_action_mask"),
                        (g, "tms_action"),
                        (g, "tms_reward"),
                        None,
                        credit,
                        self.n_features,
                    )
                )
            active = (g, "bms_active") if (g == "cs" and self.hierarchical) else None
            out.append(
                structures.Stage(
                    g,
                    "bms",
                    n,
                    self.entities(g),
                    self.action_size(g),
                    (g, "observation"),
                    (g, "action_mask"),
                    (g, "action"),
                    (g, "reward"),
                    active,
                    credit,
                    self.n_features,
                )
            )
        return out
