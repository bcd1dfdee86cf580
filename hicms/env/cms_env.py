"""``CmsEnv``: the paper's cross-domain mission scheduling as a batched multi-agent TorchRL environment.

Agents are satellites in two groups, ``cs`` (cross-domain satellites) and ``ncs``, in TorchRL's multi-agent
layout; the entries, specs and decision stages are ``hicms.env.layout``'s.

Example:
    >>> from hicms.env import make_env
    >>> env = make_env(["scenario=k2", "env.batch_size=2"])
    >>> td = env.rollout(3, env.rand_action)
    >>> td["next", "metrics", "generated"].shape
    torch.Size([2, 3])
"""

from __future__ import annotations

import dataclasses
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs import EnvBase

from hicms.config import ConfigError, EnvSetup, PlanConfig, compose, env_setup, integer_key, plan_config
from hicms.env import dynamics, structures
from hicms.env.episodes import EpisodeDraws, MissionBatch, stack_pools
from hicms.env.faults import EpisodeFaults, realize
from hicms.env.layout import COUNTERS, GROUPS, SLOT_COUNTERS, EnvLayout
from hicms.env.observations import Observer
from hicms.env.routes import StationAwareRoutes, delivery_slot, earliest_delivery
from hicms.env.tables import LinkTables, StaticTables, at_slot, build_tables
from hicms.missions import mission_classes
from hicms.network.contact_plan import ContactPlan, build_contact_plan

REWARD_CLIP = 2.0  # rewards are clipped to [-REWARD_CLIP, REWARD_CLIP] in reward_scale_gbit units


class CmsEnv(EnvBase):
    """Batched CMS environment over one contact plan; each batch entry draws its own missions."""

    batch_locked = True

    def __init__(
        self,
        plan: ContactPlan,
        setup: EnvSetup,
        device: torch.device | str | None = None,
        seed: int = 0,
        antennas_per_station: int | None = None,
        *,
        domains: list,
    ):
        """``domains``: the scenario's domains (``DomainConfig``), whose mission loads the env draws; their names
        and constellations must be the plan's (the plan carries no loads)."""
        device = torch.device(device or "cpu")
        super().__init__(device=device, batch_size=torch.Size([setup.env.batch_size]))
        self.plan = plan.to(device)
        self.setup = setup
        self.structure = setup.env.action_structure
        self.features = structures.FEATURES[setup.env.observation]
        self.antennas = antennas_per_station
        domains = list(domains)
        if len(domains) != len(plan.domains):
            raise ConfigError(
                f"scenario.domains: {len(domains)} domains, the contact plan's {len(plan.domains)}: the plan "
                "was built for another scenario"
            )
        for mine, theirs in zip(domains, plan.domains, strict=True):
            flown = mine.constellation.filled_from(theirs.constellation)
            if (mine.name, flown) != (theirs.name, theirs.constellation):
                raise ConfigError(
                    f"scenario.domains: domain {mine.name!r} does not match the contact plan's "
                    f"{theirs.name!r}: the plan was built for another scenario"
                )
        domains = [
            dataclasses.replace(m, constellation=t.constellation)
            for m, t in zip(domains, plan.domains, strict=True)
        ]
        self.domains = domains
        self.classes = mission_classes(domains, plan.n_slots, setup.missions, setup.mode.burst)
        sat_domain, is_cs = plan.topology.sat_domain.cpu(), plan.topology.sat_is_cs.cpu()
        for mc in self.classes:
            name = domains[mc.domain].name
            kinds = is_cs[sat_domain == mc.domain]
            setup.resources.check_volume_fits(
                "mode.burst.volume_gbit" if mc.burst else f"domain {name}'s missions.volume_gbit",
                mc.volume_gbit,
                name,
                has_cs=bool(kinds.any()),
                has_ncs=not bool(kinds.all()),
            )
        self.tables: StaticTables = build_tables(
            self.plan, setup, self.classes, self._sgl_reference_rate(), device
        )
        self.n_aux = plan.topology.n_aux
        self.n_relays = self.tables.n_relays
        # the store-and-forward credit comes as its own entry; a team reward has no relay credit (only
        # same_slot's two-hop dynamics remain of the reading under it)
        team_credit = "same_slot" if setup.env.relay_credit == "same_slot" else "none"
        self._relay_credit = setup.env.relay_credit if setup.env.reward == "individual" else team_credit
        self._deferred_credit = self._relay_credit == "store_forward"
        self.group_index = {"cs": self.tables.cs_index, "ncs": self.tables.ncs_index}
        self.group_map = {g: [f"{g}_{int(i)}" for i in idx] for g, idx in self.group_index.items()}
        # faults (beyond the paper): each episode's realized links, [B, T, ...]; None: the plan happens as
        # planned, and the step reads the plan's tables
        self.faults = setup.faults if setup.faults.active else None
        self.draws = EpisodeDraws(
            self.batch_size[0],
            self.plan,
            self.classes,
            [dom.constellation.n_sats for dom in domains],
            setup.missions.generation == "exact",
            self.faults,
            self.device,
        )
        self._batch: MissionBatch | None = None
        self._links: LinkTables | None = None
        self._station_up: torch.Tensor | None = None  # [B, T, G] under faults: which stations are up
        self._routes = self._station_routes = None  # env.observation=route: CGR's routes, as stations change
        if setup.env.observation == "route":
            self._routes = earliest_delivery(self.tables, wait="idle")
            self._station_routes = StationAwareRoutes(self.tables, self.plan.sgl_visible, self._routes)
        self._state: TensorDict | None = None
        self._used: int | None = None  # the mission buffer's used-column bound (dynamics.used_width)
        self.layout = EnvLayout(
            group_sizes={g: len(idx) for g, idx in self.group_index.items()},
            structure=self.structure,
            n_aux=self.n_aux,
            n_relays=self.n_relays,
            n_features=len(self.features),
            tms_state=setup.env.tms_state,
            n_domains=plan.n_domains,
            credit_lags=self.credit_lags if self._deferred_credit else None,
        )
        specs = self.layout.specs()
        self.full_observation_spec_unbatched = specs["observation"]
        self.full_action_spec_unbatched = specs["action"]
        self.full_reward_spec_unbatched = specs["reward"]
        self.full_done_spec_unbatched = specs["done"]
        self._build_observation_tables()
        self.set_seed(seed)

    # ----------------------------------------------------------------- specs
    def _sgl_reference_rate(self) -> float:
        rates = self.plan.sgl_rate_mbps[self.plan.sgl_visible]
        return float(rates.max()) if rates.numel() else 1.0

    @property
    def credit_lags(self) -> int:
        """L of ``deferred_credit``: a mission relayed in slot t0 can be downlinked at most its survival - 1
        slots later (dynamics.store_forward_credit)."""
        return max(self.tables.max_survival - 1, 1)

    # ----------------------------------------------------------------- seeding, missions and faults
    def _set_seed(self, seed: int | None) -> None:
        self.draws.set_seed(seed)

    def script_missions(self, missions: list[dict[str, Any]] | None) -> None:
        """Replace the random draws by given missions, one dict per batch entry with 1-D ``created`` (slot),
        ``origin`` (satellite) and ``cls`` (index into ``self.classes``); ``None`` restores random draws.
        Takes effect at the next reset (hand-computed tests, the bound's scenarios)."""
        self.draws.script_missions(missions)

    def script_faults(self, faults: list[EpisodeFaults] | None) -> None:
        """Replace the fault draws by given faults, one ``EpisodeFaults`` ([T, ...]) per batch entry; ``None``
        restores the configured draws. Takes effect at the next reset (hand-computed tests, replays)."""
        self.draws.script_faults(faults)

    # ----------------------------------------------------------------- reset and step
    def _reset(
        self, tensordict: TensorDictBase | None = None, seed: int | None = None, **kwargs
    ) -> TensorDictBase:
        if seed is not None:
            self._set_seed(seed)
        b_size = self.batch_size[0]
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(b_size, -1).any(-1).cpu()
        else:
            mask = torch.ones(b_size, dtype=torch.bool)
        if self._state is None:
            mask = torch.ones(b_size, dtype=torch.bool)
        self.draws.redraw(torch.nonzero(mask).squeeze(-1).tolist())
        self._batch = stack_pools(self.draws.pools, self.tables, self.device)
        if self.draws.may_fault:
            self._realize_faults()
        with torch.inference_mode():  # the simulator's own state: see ``_step``
            if self._state is not None:
                self._state = self._resized(self._state, self._batch.max_alive)
            width = self._batch.max_alive if self._state is None else self._state["holder"].shape[1] - 1
            fresh = dynamics.new_state(
                b_size, self.plan.n_sats, width, self.device, credit_slots=self._deferred_credit
            )
            fresh["battery_j"][:] = self.tables.battery_max * self.setup.resources.initial_battery_fraction
            if self._state is None:
                self._state = fresh
            else:
                dev_mask = mask.to(self.device)
                self._state[dev_mask] = fresh[dev_mask]
            self._reset_counters(mask.to(self.device))
            self._used = dynamics.collect(
                self._state, self._batch.arrivals, self.tables, self._counters, rows=mask.to(self.device)
            )
        out = self._observe(bms_active=None)
        done = torch.zeros(b_size, 1, dtype=torch.bool, device=self.device)
        self._write_done(out, done)
        return out

    def _resized(self, state: TensorDict, width: int) -> TensorDict:
        """Grow the mission buffer to ``width`` (+ scratch) without touching live entries."""
        current = state["holder"].shape[1] - 1
        if width <= current:
            return state
        pad = width - current
        for name in (name for name in dynamics.BUFFERS if name in state.keys()):
            value = state[name]
            fill = {"holder": self.plan.n_sats, "deadline": dynamics.FREE_DEADLINE, "credit_slot": -1}.get(
                name, 0
            )
            extra = torch.full((value.shape[0], pad), fill, dtype=value.dtype, device=value.device)
            state.set(name, torch.cat((value[:, :current], extra, value[:, current:]), 1), inplace=False)
        return state

    def _reset_counters(self, mask: torch.Tensor) -> None:
        b_size, k = self.batch_size[0], self.plan.n_domains
        zeros = {
            name: torch.zeros(b_size, dtype=torch.long, device=self.device)
            for name in COUNTERS + SLOT_COUNTERS
        }
        zeros["completed_matrix"] = torch.zeros(b_size, k, k, dtype=torch.long, device=self.device)
        zeros["generated_by_origin"] = torch.zeros(b_size, k, dtype=torch.long, device=self.device)
        fresh = TensorDict(zeros, batch_size=[b_size], device=self.device)
        if getattr(self, "_counters", None) is None:
            self._counters = fresh
        else:
            self._counters[mask] = fresh[mask]

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        choice, bms_active = self._choices(tensordict)
        # the simulator's state and counters are inference tensors, advanced under inference mode, which skips
        # autograd's bookkeeping on each of the step's ~500 small ops (~15 % of the step on CPU); everything
        # handed out (observations, rewards, metrics) is computed outside it, so a rollout's tensors stay
        # ordinary ones that a loss can backpropagate through
        with torch.inference_mode():
            out = dynamics.step_slot(
                self._state,
                choice,
                self.tables,
                self._counters,
                self.antennas,
                self._batch.key_span,
                used=self._used,
                relay_credit=self._relay_credit,
                links=self._links,
            )
            self._used = dynamics.collect(
                self._state, self._batch.arrivals, self.tables, self._counters, used=self._used
            )
        scale = self.setup.env.reward_scale_gbit
        if self.setup.env.reward == "team":
            team = (out["downlinked_gbit"].sum(1) - out["rejected_gbit"].sum(1)) / self.plan.n_sats
            reward = (team[:, None] / scale).clamp(-REWARD_CLIP, REWARD_CLIP).expand(-1, self.plan.n_sats)
        else:
            reward = (
                (out["downlinked_gbit"] + out["origin_credit_gbit"] - out["rejected_gbit"]) / scale
            ).clamp(-REWARD_CLIP, REWARD_CLIP)
        result = self._observe(bms_active=bms_active)
        for g in GROUPS:
            r = reward[:, self.group_index[g]].float()[..., None]
            result[g, "reward"] = r
            if self._deferred_credit:
                result[g, "deferred_credit"] = out["deferred_credit_gbit"][:, self.group_index[g]] / scale
            if g == "cs" and self.structure == "hierarchical":
                # the TMS reward equals the CS's reward: own-domain BMS reward, or the IDL's credit and rejection
                result[g, "tms_reward"] = r.clone()
        done = (self._state["t"] >= self.plan.n_slots)[:, None]
        self._write_done(result, done)
        return result

    def _write_done(self, out: TensorDictBase, done: torch.Tensor) -> None:
        false = torch.zeros_like(done)
        for key, value in (("done", done), ("truncated", done), ("terminated", false)):
            out[key] = value
            for g in GROUPS:
                n = len(self.group_index[g])
                out[g, key] = value[:, None, :].expand(-1, n, 1).clone()

    # ----------------------------------------------------------------- actions
    def _choices(self, td: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor | None]:
        b_size, n_sats = self.batch_size[0], self.plan.n_sats
        choice = torch.full((b_size, n_sats), self.n_relays + 1, dtype=torch.long, device=self.device)
        bms_active = None
        for g in GROUPS:
            idx = self.group_index[g]
            action = self._checked(td, g, "action")
            if g == "cs" and self.structure == "flat":
                group_choice = action
            else:
                group_choice = structures.bms_to_choice(action, self.n_relays)
            if g == "cs" and self.structure == "hierarchical":
                tms = self._checked(td, g, "tms_action")
                group_choice = structures.tms_to_choice(tms, group_choice, self.n_aux, self.n_relays)
                bms_active = (tms == 0)[..., None]
            choice[:, idx] = group_choice
        return choice, bms_active

    def _checked(self, td: TensorDictBase, group: str, name: str) -> torch.Tensor:
        key = (group, name)
        action = td.get(key, None)
        if action is None:
            raise KeyError(f"action entry {key} is missing from the tensordict passed to step()")
        n = len(self.group_index[group])
        if action.shape != (self.batch_size[0], n):
            raise ValueError(
                f"action {key} has shape {tuple(action.shape)}; expected "
                f"{(self.batch_size[0], n)} (batch, agents)"
            )
        action = action.to(self.device).long()
        if self.setup.env.check_actions:
            mask = self._masks[(group, f"{name}_mask")]
            size = mask.shape[-1]
            bad = (action < 0) | (action >= size)
            if bad.any():
                b, a = (int(x) for x in torch.nonzero(bad)[0])
                raise ValueError(f"action {key}[{b}, {a}] = {int(action[b, a])} is outside [0, {size - 1}]")
            allowed = mask.gather(-1, action[..., None])[..., 0]
            if not allowed.all():
                b, a = (int(x) for x in torch.nonzero(~allowed)[0])
                raise ValueError(
                    f"action {key}[{b}, {a}] = {int(action[b, a])} is masked (infeasible) for agent "
                    f"{self.group_map[group][a]} at slot {int(self._state['t'][b])}"
                )
        return action

    # ----------------------------------------------------------------- observations
    def _build_observation_tables(self) -> None:
        """What an observation reads that depends only on the slot or the topology, computed once: the
        joint states' index tables (``Observer``) and every group's masks per slot."""
        self.observer = Observer(
            self.plan.topology.relay_sat,
            self.group_index,
            self.structure,
            self.features,
            self.setup.env.tms_state,
        )
        self._mask_table = self._masks_of(self.tables.feasible)

    def _masks_of(self, feasible: torch.Tensor) -> dict[tuple[str, str], torch.Tensor]:
        """Every group's masks per slot from flat feasibility [..., T, N, L+2] (the plan's, or each
        scenario's realized one under faults)."""
        direct = self.structure == "direct"
        out = {}
        for g in GROUPS:
            own = feasible[..., self.group_index[g], :]
            if g == "cs" and self.structure == "flat":
                out[(g, "action_mask")] = structures.flat_mask(own)
            else:
                out[(g, "action_mask")] = structures.bms_mask(own, direct_only=direct)
            if g == "cs" and self.structure == "hierarchical":
                out[(g, "tms_action_mask")] = structures.tms_mask(
                    own, self.n_aux, self.setup.env.tms_aux_when
                )
        return out

    def _realize_faults(self) -> None:
        """Each scenario's realized links and masks for its episode's faults (``hicms.env.faults``)."""
        faults = EpisodeFaults.stack(self.draws.faults)
        self._links = realize(self.plan, faults, self.setup.faults.rain.rate_factor)
        self._station_up = ~faults.station_down
        self._mask_table = self._masks_of(self._links.feasible)

    def _at_slot(self, table: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
        """[B, ...] rows of slot t [B] of a per-slot table: [T, ...], or [B, T, ...] under faults."""
        return at_slot(table, t, per_scenario=self._links is not None)

    def episode_tables(self, b: int) -> StaticTables:
        """The tables of scenario ``b``'s episode as it happens: the plan's, or under faults its realized plan
        (what the bound solves on: an oracle that knows every fault)."""
        if self._links is None:
            return self.tables
        links = self._links
        return dataclasses.replace(
            self.tables,
            feasible=links.feasible[b],
            rate_mbps=links.rate_mbps[b],
            best_station=links.best_station[b],
            best_elevation=links.best_elevation[b],
            sgl_mean_rate_mbps=links.sgl_mean_rate_mbps[b],
        )

    @property
    def may_fault(self) -> bool:
        """Whether the links an episode steps on can differ from the plan's (configured or scripted faults)."""
        return self.draws.may_fault

    @property
    def station_up(self) -> torch.Tensor | None:
        """[B, T, G] bool under faults: which stations are up in each slot of each scenario's episode (what
        ``env.observation=station_state`` and ``algorithm=cgr_station`` read of the current slot); None
        without faults, every station up."""
        return self._station_up

    @property
    def links(self) -> StaticTables | LinkTables:
        """The links the scenarios step on: the plan's tables ([T, ...]), or under faults each scenario's
        realized ones since the last reset ([B, T, ...]); CGR replans and the bound solves on them."""
        return self.tables if self._links is None else self._links

    def _observe(self, bms_active: torch.Tensor | None) -> TensorDict:
        b_size = self.batch_size[0]
        t = self._state["t"].clamp(max=self.plan.n_slots - 1)
        rate = self._at_slot(self.links.sgl_mean_rate_mbps, t)
        up = None if self._station_up is None else self._at_slot(self._station_up, t)
        ahead = self._slots_to_delivery(t, up) if self.features == structures.ROUTE_FEATURES else None
        table = self.observer.feature_table(self._state, self.tables, rate, up, ahead)
        states = self.observer.joint_states(table)
        out = TensorDict({}, batch_size=[b_size], device=self.device)
        self._masks = {}
        for g in GROUPS:
            n_g = len(self.group_index[g])
            mask = self._at_slot(self._mask_table[(g, "action_mask")], t)
            group = {"observation": states[g]["observation"], "action_mask": mask}
            self._masks[(g, "action_mask")] = mask
            self.full_action_spec[g, "action"].update_mask(mask)
            if g == "cs" and self.structure == "hierarchical":
                tms_mask = self._at_slot(self._mask_table[(g, "tms_action_mask")], t)
                group["tms_observation"] = states[g]["tms_observation"]
                group["tms_action_mask"] = tms_mask
                self._masks[(g, "tms_action_mask")] = tms_mask
                self.full_action_spec[g, "tms_action"].update_mask(tms_mask)
                group["bms_active"] = (
                    bms_active
                    if bms_active is not None
                    else torch.ones(b_size, n_g, 1, dtype=torch.bool, device=self.device)
                )
            out[g] = TensorDict(group, batch_size=[b_size, n_g], device=self.device)
        out["metrics"] = self._metrics()
        return out

    def _slots_to_delivery(self, t: torch.Tensor, up: torch.Tensor | None) -> torch.Tensor:
        """[B, N] slots from t to the earliest delivery of data held at each satellite: its first step over
        the links up now (as CGR replans it) towards the routes of slot t + 1 over the nominal plan without
        the stations down now (``hicms.env.routes.StationAwareRoutes``); T where none is due."""
        key, _ = self._station_routes.first_step(self._at_slot(self.links.feasible, t), t, up)
        slot = delivery_slot(key, self._routes.span, self.plan.n_slots)
        return torch.where(slot >= self.plan.n_slots, self.plan.n_slots, slot - t[:, None]).float()

    def _metrics(self) -> TensorDict:
        c = self._counters
        stored = self._state["stored_count"].sum(1)
        matrix = c["completed_matrix"]
        by_deliverer = matrix.sum(2)
        cm_from = (matrix * self.tables.domain_is_cm[None, None, :]).sum(2)
        values = {name: c[name].clone() for name in COUNTERS + SLOT_COUNTERS}
        values.update(
            stored=stored,
            generated_by_origin=c["generated_by_origin"].clone(),
            completed_by_origin=matrix.sum(1),
            completed_by_deliverer=by_deliverer,
            completed_matrix=matrix.clone(),
            mcr=(c["completed"].float() / c["generated"].clamp_min(1).float()),
            cm_share_by_deliverer=cm_from.float() / by_deliverer.clamp_min(1).float(),
            slot=self._state["t"].clone(),
        )
        return TensorDict(values, batch_size=[self.batch_size[0]], device=self.device)

    def stages(self) -> list[structures.Stage]:
        """Decision stages in decision order: the CSs' TMS (hierarchical only), then each group's BMS."""
        return self.layout.stages()

    @property
    def episode_seeds(self) -> torch.Tensor:
        """Seeds of the missions drawn at the last reset, one per batch entry (checkpoints store them)."""
        return self.draws.episode_seeds

    @property
    def next_episode_seeds(self) -> torch.Tensor:
        """Seeds of the missions the next reset draws (a checkpoint taken before a fresh collector's reset)."""
        return self.draws.next_seeds

    def restore_episode_seeds(self, seeds: torch.Tensor) -> None:
        """Make the next reset redraw the episode that ``seeds`` drew (resume after a checkpoint)."""
        self.draws.restore(seeds)

    # ----------------------------------------------------------------- introspection for tests and baselines
    @property
    def state(self) -> TensorDict:
        """The live simulator state (buffers, battery, slot): inference tensors, so read-only outside
        ``torch.inference_mode`` (``.clone()`` gives an ordinary copy)."""
        return self._state

    @property
    def missions(self) -> TensorDict:
        """The missions of the last reset, [B, M] (origin, cls, created, deadline, serving rank ``key``),
        padded with ``created = n_slots``: what the bound plans for, the same draw the agents face."""
        return self._batch.pool

    @property
    def used_columns(self) -> int | None:
        """The bound the next step narrows the mission buffer to: every column from here on is free. It only
        grows between resets (the highest column the episode has needed); None before the first reset."""
        return self._used


def make_env(
    overrides: list[str] | None = None,
    cfg: Any = None,
    plan: ContactPlan | None = None,
    device: str | None = None,
    config_dir: str | None = None,
) -> CmsEnv:
    """Build an environment from Hydra overrides (with the user's ``config_dir`` on the search path, see
    ``hicms.config.compose``) or a composed config; reuse ``plan`` when given."""
    cfg = cfg if cfg is not None else compose(overrides, config_dir=config_dir)
    return env_from_config(cfg, plan=plan, device=device)


def env_from_config(
    cfg: Any,
    plan: ContactPlan | None = None,
    device: str | None = None,
    batch_size: int | None = None,
    seed: int | None = None,
) -> CmsEnv:
    """The environment a composed config describes (tests, notebooks; the entry points build theirs from
    their checked run configuration, ``env_for``); ``plan`` (built from an equal scenario) is reused."""
    device = device or cfg.get("device", "cpu")
    if str(device).startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device={device!r}: CUDA is not available on this machine")
    if seed is None:
        seed = integer_key(cfg, "seed", minimum=0) if "seed" in cfg else 0
    return env_for(plan_config(cfg), env_setup(cfg), plan, device, seed, batch_size)


def env_for(
    plan_cfg: PlanConfig,
    setup: EnvSetup,
    plan: ContactPlan | None,
    device: str,
    seed: int,
    batch_size: int | None = None,
) -> CmsEnv:
    """The environment of checked sections: the scenario's ``plan_cfg`` (its plan built unless ``plan``, of
    an equal scenario, is given) and the env ``setup``, ``batch_size`` scenarios side by side (default
    ``env.batch_size``)."""
    if batch_size is not None:
        if batch_size <= 0:
            raise ConfigError(f"batch_size={batch_size!r}: must be a positive count")
        setup = dataclasses.replace(setup, env=dataclasses.replace(setup.env, batch_size=batch_size))
    setup.faults.check_slot_length(plan_cfg.time.slot_s)
    if plan is None:
        plan = build_contact_plan(plan_cfg, device="cpu")
    return CmsEnv(
        plan,
        setup,
        device=device,
        seed=seed,
        antennas_per_station=plan_cfg.ground.antennas_per_station,
        domains=list(plan_cfg.scenario.domains.values()),
    )
