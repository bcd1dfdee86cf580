"""CmsEnv properties: specs for every scenario, mode and action structure; invariants under random feasible
actions (hypothesis); batched equals one by one; seeded resets; bad input.

Plans are short (a few slots) and carry each domain's total scaled to the plan length, so the load per
satellite and slot is the paper's (``realistic_load``); the hypothesis tests multiply it and shrink storage
and batteries so that rejection, drops, expiry and the energy cut all happen. Envs are built from a cached
plan, the scenario's domains with their totals scaled, and an edited ``EnvSetup``: composing a Hydra config
per example would dominate.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import pytest
import torch
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st
from tensordict import TensorDict, TensorDictBase
from tiny_scenarios import one_intra_op_thread  # noqa: F401 (autouse fixture)
from torchrl.envs.utils import check_env_specs

from hicms.config import (
    ACTION_STRUCTURES,
    RELAY_CREDITS,
    TMS_AUX_WHEN,
    ConfigError,
    EnvSetup,
    compose,
    env_setup,
    plan_config,
)
from hicms.env import CmsEnv, dynamics, make_env
from hicms.network.contact_plan import ContactPlan, build_contact_plan

SCENARIOS = ("k2", "k3", "k4", "k5", "k6")
MODES = ("common", "burst")
PAPER_SLOTS = 216  # the domains' mission totals are per 216-slot cycle
# reproducible (derandomized), no deadline; no shrinking: an example is a whole episode, the failing one shown
PROPERTY_SETTINGS = dict(
    deadline=None,
    derandomize=True,
    database=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.too_slow],
)


def realistic_load(scenario: str, n_slots: int, factor: float = 1.0) -> list:
    """The scenario's domains with each total scaled to the plan's length: the paper's missions per satellite
    and slot."""
    return [
        dataclasses.replace(
            d,
            missions=dataclasses.replace(
                d.missions,
                common_total=max(1, round(d.missions.common_total * factor * n_slots / PAPER_SLOTS)),
            ),
        )
        for d in scenario_domains(scenario)
    ]


@lru_cache(maxsize=8)
def scenario_domains(scenario: str) -> tuple:
    return tuple(plan_config(compose([f"scenario={scenario}"])).scenario.domains.values())


@lru_cache(maxsize=8)
def short_plan(scenario: str, n_slots: int) -> ContactPlan:
    return build_contact_plan(plan_config(compose([f"scenario={scenario}", f"time.n_slots={n_slots}"])))


@lru_cache(maxsize=2)
def base_setup(mode: str) -> EnvSetup:
    return env_setup(compose([f"mode={mode}"]))


def env_for(
    scenario: str,
    n_slots: int,
    mode: str = "common",
    structure: str = "hierarchical",
    batch: int = 1,
    seed: int = 0,
    load: float = 1.0,
    generation: str = "poisson",
    check_actions: bool = True,
    env_options: dict | None = None,
    **resources: float,
) -> CmsEnv:
    """An env over a cached short plan, its setup edited from the composed defaults (no compose per env);
    ``env_options``: further ``EnvConfig`` fields."""
    base = base_setup(mode)
    setup = dataclasses.replace(
        base,
        env=dataclasses.replace(
            base.env,
            batch_size=batch,
            action_structure=structure,
            check_actions=check_actions,
            **(env_options or {}),
        ),
        missions=dataclasses.replace(base.missions, generation=generation),
        resources=dataclasses.replace(base.resources, **resources),
    )
    return CmsEnv(
        short_plan(scenario, n_slots), setup, seed=seed, domains=realistic_load(scenario, n_slots, load)
    )


def action_keys(env: CmsEnv) -> list[tuple[str, str, str]]:
    """(group, action, observation) names of every decision, masks being ``{action}_mask``."""
    keys = [("cs", "action", "observation"), ("ncs", "action", "observation")]
    if env.structure == "hierarchical":
        keys.append(("cs", "tms_action", "tms_observation"))
    return keys


def observation_policy(env: CmsEnv, td: TensorDictBase) -> TensorDictBase:
    """A deterministic policy of the observations: the feasible action whose entity has the emptiest storage.

    Action i < hold addresses entity i of its observation (own/mean state first, then the relays).
    """
    for g, name, obs_name in action_keys(env):
        mask = td[g, f"{name}_mask"]
        n_act = mask.shape[-1]
        score = torch.zeros(mask.shape)
        score[..., : n_act - 1] = 2.0 - td[g, obs_name][..., 0, : n_act - 1]
        score -= 1e-3 * torch.arange(n_act)
        td[g, name] = torch.where(mask, score, -torch.inf).argmax(-1)
    return td


def flat_choices(env: CmsEnv, td: TensorDictBase) -> torch.Tensor:
    """Test oracle: per-satellite flat choice [B, N] (0 downlink, 1..L relays, L + 1 hold) of the actions."""
    hold, n_aux = env.n_relays + 1, env.n_aux
    choice = torch.full((env.batch_size[0], env.plan.n_sats), hold, dtype=torch.long)
    for g, idx in env.group_index.items():
        a = td[g, "action"]
        if not (g == "cs" and env.structure == "flat"):
            a = torch.where(a == 5, hold, a)  # BMS: 0 downlink, 1..4 ISLs, 5 hold
        if g == "cs" and env.structure == "hierarchical":
            tms = td[g, "tms_action"]
            a = torch.where(tms == 0, a, torch.where(tms <= n_aux, 4 + tms, hold))
        choice[:, idx] = a
    return choice


def assert_conserved(metrics: TensorDictBase, state: TensorDictBase) -> None:
    m = metrics
    assert torch.equal(m["generated"], m["completed"] + m["expired"] + m["dropped"] + m["stored"])
    assert torch.equal(m["stored"], (state["holder"] < state["battery_j"].shape[1]).sum(1))
    assert torch.equal(m["completed"], m["completed_common"] + m["completed_burst"])
    assert torch.equal(m["completed_by_origin"].sum(-1), m["completed"])
    assert torch.equal(m["completed_by_deliverer"].sum(-1), m["completed"])
    assert torch.equal(m["generated_by_origin"].sum(-1), m["generated"])
    assert bool((m["completed_by_origin"] <= m["generated_by_origin"]).all())


def assert_resources_within_bounds(env: CmsEnv) -> None:
    tables, state = env.tables, env.state
    n = env.plan.n_sats
    storage = torch.zeros(env.batch_size[0], n + 1, dtype=torch.float64)
    holder = state["holder"]  # N marks a free entry
    stored = holder < n
    volume = torch.where(stored, tables.class_volume.double()[state["cls"]], 0.0)
    storage.scatter_add_(1, holder, volume)
    assert bool((storage[:, :-1] <= tables.storage_max.double() + 1e-6).all()), "storage above B_max"
    # the per-satellite totals the step and collection maintain agree with a rescan of the buffer
    count = torch.zeros(env.batch_size[0], n + 1, dtype=torch.long).scatter_add_(1, holder, stored.long())
    deadlines = torch.zeros(env.batch_size[0], n + 1, dtype=torch.long).scatter_add_(
        1, holder, torch.where(stored, state["deadline"], 0)
    )
    assert bool((holder[:, env.used_columns :] == n).all()), (
        "a stored mission lies beyond the used-column bound"
    )
    # each stored mission carries its class's volume, in Gbit and in whole bits; a free entry (the scratch
    # column aside) carries a deadline no slot reaches
    class_volume = tables.class_volume.double()[state["cls"]]
    assert torch.equal(state["volume"][stored], class_volume[stored])
    assert torch.equal(state["units"][stored], (class_volume[stored] * 1e9).round().long())
    free = ~stored[:, :-1]
    assert bool((state["deadline"][:, :-1][free] == dynamics.FREE_DEADLINE).all()), "a free entry can expire"
    assert torch.equal(state["stored_count"], count[:, :-1]), "maintained mission counts drifted"
    assert torch.equal(state["deadline_sum"], deadlines[:, :-1]), "maintained deadline sums drifted"
    assert torch.allclose(state["stored_gbit"], storage[:, :-1], atol=1e-9), "maintained storage drifted"
    battery = state["battery_j"]
    assert bool((battery >= 0).all()) and bool((battery <= tables.battery_max + 1e-9).all())


def check_slot(env: CmsEnv, before: TensorDictBase, choice: torch.Tensor, nxt: TensorDictBase) -> None:
    """Invariants of one slot, from the state before and after and the chosen flat choices. Under
    ``env.relay_credit=same_slot`` a mission may also leave its satellite over the chosen relay link when
    the relay downlinks in the slot (two hops)."""
    after, tables = env.state, env.tables
    t = before["t"][0].item()
    b_idx = torch.arange(choice.shape[0])[:, None]
    hb, ha = before["holder"], after["holder"]
    n = env.plan.n_sats
    was = hb < n
    # a buffer entry keeps its position while stored; the key (which encodes the creation slot) tells a
    # surviving mission from a new arrival collected into a freed entry
    same = was & (ha < n) & (after["key"] == before["key"])
    moved = same & (ha != hb)
    removed = was & ~same
    sender = hb.clamp(max=n - 1)
    c = choice[b_idx, sender]  # [B, W] the holder's choice
    feasible = tables.feasible[t][sender, c]
    # moves only over the chosen, feasible relay link; downlinks only where the chosen SGL is feasible
    relay_target = tables.choice_target[sender, c]
    ok = (c >= 1) & (c <= env.n_relays) & feasible & (relay_target == ha)
    assert bool((~moved | ok).all()), (
        "a mission moved other than over its holder's chosen feasible relay link"
    )
    expiring = before["deadline"] <= t + 1
    down_ok = (c == 0) & feasible
    if env.setup.env.relay_credit == "same_slot":
        relay = relay_target.clamp_min(0)
        relay_down = (choice[b_idx, relay] == 0) & tables.feasible[t][relay, 0] & (relay_target >= 0)
        down_ok = down_ok | ((c >= 1) & (c <= env.n_relays) & feasible & relay_down)
    assert bool((~removed | down_ok | expiring).all()), "a mission left its satellite without a link"
    # each completion removes one distinct stored mission: nothing is delivered twice
    slot_completed, slot_expired = nxt["metrics", "slot_completed"], nxt["metrics", "slot_expired"]
    assert torch.equal(removed.sum(1), slot_completed + slot_expired)
    assert bool(((removed & ~expiring).sum(1) <= slot_completed).all())
    assert bool(((removed & ~down_ok).sum(1) <= slot_expired).all())
    # nothing stored outlives its survival
    assert bool(((ha >= n) | (after["deadline"] > t + 1)).all()), "a stored mission outlived its survival"
    # a satellite that sent or received ends the slot's consumption at or above E_min
    harvest = tables.harvest_j[t]
    e_max, e_min = tables.battery_max, tables.battery_min
    battery = after["battery_j"]
    clipped = battery >= e_max - 1e-9
    drained_at_least = torch.where(clipped, e_max - harvest, battery - harvest)
    conclusive = ~clipped | (e_max - harvest >= e_min)  # a full battery may hide what the slot drained
    n = env.plan.n_sats
    active = torch.zeros(choice.shape[0], n + 1, dtype=torch.bool)
    definite_send = moved | (removed & ~expiring)
    active.scatter_(1, torch.where(definite_send, hb, n), True, reduce="add")
    active.scatter_(1, torch.where(moved, ha, n), True, reduce="add")
    active = active[:, :n] & conclusive
    assert bool((~active | (drained_at_least >= e_min - 1e-6)).all()), "a transmission went below E_min"
    # consumption is never negative: at most E_o is saved, harvest added, E_max the cap
    ceiling = torch.minimum((before["battery_j"] - tables.nominal_j).clamp_min(0) + harvest, e_max)
    assert bool((battery <= ceiling + 1e-6).all()), "a battery gained more than its harvest"


def assert_actions_within_masks(env: CmsEnv, td: TensorDictBase) -> None:
    for g, name, _ in action_keys(env):
        mask = td[g, f"{name}_mask"]
        assert bool(mask.any(-1).all()), f"an all-False row in {(g, name)}_mask"
        assert bool(mask.gather(-1, td[g, name][..., None]).all()), f"a masked {(g, name)} was sampled"


def assert_same_td(a: TensorDictBase, b: TensorDictBase, where: str) -> None:
    keys = sorted(a.keys(include_nested=True, leaves_only=True), key=str)
    assert keys == sorted(b.keys(include_nested=True, leaves_only=True), key=str)
    for key in keys:
        assert torch.equal(a[key], b[key]), f"{where}: {key} differs"


# ---------------------------------------------------------------------------------------------- specs
@pytest.mark.parametrize("structure", ACTION_STRUCTURES)
@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_specs_pass_check_env_specs(scenario, mode, structure):
    env = env_for(scenario, 6, mode, structure, batch=2)
    check_env_specs(env, seed=3)
    td = env.reset()
    assert set(env.group_map) == {"cs", "ncs"}
    assert len(env.group_map["cs"]) + len(env.group_map["ncs"]) == env.plan.n_sats
    assert_actions_within_masks(env, env.rand_action(td))


@pytest.mark.parametrize("structure", ["hierarchical", "flat"])
@pytest.mark.parametrize("relay_credit", ["same_slot", "store_forward"])
def test_specs_pass_check_env_specs_under_the_relay_credit_readings(relay_credit, structure):
    """store_forward adds (group, "deferred_credit") [n, L] to the reward spec; the rollout must match it."""
    env = env_for("k2", 6, "common", structure, batch=2, env_options={"relay_credit": relay_credit})
    check_env_specs(env, seed=3)
    deferred = relay_credit == "store_forward"
    for g in ("cs", "ncs"):
        assert ((g, "deferred_credit") in env.full_reward_spec.keys(True)) == deferred
    if deferred:
        assert env.full_reward_spec["ncs", "deferred_credit"].shape[-1] == env.tables.max_survival - 1


# ---------------------------------------------------------------------------------------------- invariants
@settings(max_examples=60, **PROPERTY_SETTINGS)
@given(
    scenario=st.sampled_from(["k2", "k3"]),
    mode=st.sampled_from(MODES),
    structure=st.sampled_from(ACTION_STRUCTURES),
    seed=st.integers(0, 10_000),
    batch=st.integers(1, 3),
    # the smallest holds one of D2's 3 Gbit missions (a larger volume than a storage is refused)
    ncs_storage=st.sampled_from([3.0, 6.0, 60.0]),
    ncs_battery_kj=st.sampled_from([3.0, 6.0, 100.0]),
    initial=st.sampled_from([0.3, 1.0]),
    load=st.sampled_from([1.0, 8.0]),
    generation=st.sampled_from(["poisson", "exact"]),
)
def test_invariants_hold_under_random_feasible_actions(
    scenario, mode, structure, seed, batch, ncs_storage, ncs_battery_kj, initial, load, generation
):
    env = env_for(
        scenario,
        12,
        mode,
        structure,
        batch,
        seed,
        load,
        generation,
        ncs_storage_gbit=ncs_storage,
        cs_storage_gbit=2 * ncs_storage,
        ncs_battery_kj=ncs_battery_kj,
        cs_battery_kj=2 * ncs_battery_kj,
        initial_battery_fraction=initial,
    )
    torch.manual_seed(seed)
    td = env.reset()
    assert_conserved(td["metrics"], env.state)
    assert_resources_within_bounds(env)
    for _ in range(env.plan.n_slots):
        td = env.rand_action(td)
        assert_actions_within_masks(env, td)
        choice = flat_choices(env, td)
        before = env.state.clone()
        nxt = env.step(td)["next"]
        assert_conserved(nxt["metrics"], env.state)
        assert_resources_within_bounds(env)
        check_slot(env, before, choice, nxt)
        for g in ("cs", "ncs"):
            reward = nxt[g, "reward"]
            assert bool(((reward >= -2) & (reward <= 2)).all())
            obs = nxt[g, "observation"]
            assert bool(((obs >= 0) & (obs <= 2)).all())
        td = nxt
    assert bool(td["done"].all()) and bool(td["truncated"].all()) and not bool(td["terminated"].any())


@settings(max_examples=24, **PROPERTY_SETTINGS)
@given(
    scenario=st.sampled_from(["k2", "k3"]),
    mode=st.sampled_from(MODES),
    structure=st.sampled_from(["hierarchical", "independent", "flat"]),
    relay_credit=st.sampled_from(RELAY_CREDITS),
    tms_aux_when=st.sampled_from(TMS_AUX_WHEN),
    seed=st.integers(0, 10_000),
    # the smallest holds one of D2's 3 Gbit missions (a larger mission than the storage is refused)
    ncs_storage=st.sampled_from([3.0, 6.0, 60.0]),
    ncs_battery_kj=st.sampled_from([3.0, 6.0, 100.0]),
    load=st.sampled_from([1.0, 8.0]),
)
def test_invariants_hold_under_every_reward_and_tms_reading(
    scenario, mode, structure, relay_credit, tms_aux_when, seed, ncs_storage, ncs_battery_kj, load
):
    """Conservation, storage, energy and link invariants under every ``env.relay_credit`` (same_slot moves
    missions two hops) and ``env.tms_aux_when``; a deferred credit is never negative and never more than what
    the slot delivered; under no_station no TMS may pick an IDL while its CS sees a station."""
    env = env_for(
        scenario,
        12,
        mode,
        structure,
        2,
        seed,
        load,
        env_options={"relay_credit": relay_credit, "tms_aux_when": tms_aux_when},
        ncs_storage_gbit=ncs_storage,
        cs_storage_gbit=2 * ncs_storage,
        ncs_battery_kj=ncs_battery_kj,
        cs_battery_kj=2 * ncs_battery_kj,
    )
    torch.manual_seed(seed)
    td = env.reset()
    largest_gbit = max(c.volume_gbit for c in env.classes)
    for _ in range(env.plan.n_slots):
        td = env.rand_action(td)
        assert_actions_within_masks(env, td)
        if tms_aux_when == "no_station" and structure == "hierarchical":
            station = env.tables.feasible[int(env.state["t"][0])][env.tables.cs_index, 0]
            assert not bool((td["cs", "tms_action_mask"][..., 1:-1] & station[None, :, None]).any())
        choice = flat_choices(env, td)
        before = env.state.clone()
        nxt = env.step(td)["next"]
        assert_conserved(nxt["metrics"], env.state)
        assert_resources_within_bounds(env)
        check_slot(env, before, choice, nxt)
        if relay_credit == "store_forward":
            paid = torch.cat([nxt[g, "deferred_credit"] for g in ("cs", "ncs")], 1)
            assert bool((paid >= 0).all())
            paid_gbit = paid.flatten(1).sum(1) * env.setup.env.reward_scale_gbit
            assert bool((paid_gbit <= nxt["metrics", "slot_completed"] * largest_gbit + 1e-4).all())
        td = nxt


@settings(max_examples=16, **PROPERTY_SETTINGS)
@given(
    scenario=st.sampled_from(["k2", "k3"]),
    mode=st.sampled_from(MODES),
    structure=st.sampled_from(ACTION_STRUCTURES),
    seed=st.integers(0, 10_000),
)
def test_batched_run_equals_the_same_seeds_one_by_one(scenario, mode, structure, seed):
    """Regression: an unstable sort broke serving-order ties by buffer width, which depends on the batch."""
    common = dict(load=4.0, ncs_storage_gbit=8.0, ncs_battery_kj=8.0)
    batched = env_for(scenario, 8, mode, structure, batch=3, seed=seed, **common)
    singles = [env_for(scenario, 8, mode, structure, batch=1, seed=seed + i, **common) for i in range(3)]
    td = batched.reset()
    tds = [e.reset() for e in singles]
    for slot in range(batched.plan.n_slots + 1):
        for i, single_td in enumerate(tds):
            assert_same_td(td[i : i + 1], single_td, f"slot {slot}, entry {i}")
        if slot == batched.plan.n_slots:
            break
        td = batched.step(observation_policy(batched, td))["next"]
        tds = [e.step(observation_policy(e, x))["next"] for e, x in zip(singles, tds, strict=True)]


def run_episode(env: CmsEnv, td: TensorDictBase) -> list[TensorDictBase]:
    out = [td.clone()]
    for _ in range(env.plan.n_slots):
        td = env.step(observation_policy(env, td))["next"]
        out.append(td.clone())
    return out


def test_own_and_mean_tms_state_prepends_the_cs_own_state():
    """The variant's TMS state is the paper's with the CS's own state (its BMS entity 0) in front."""
    plan = short_plan("k3", 6)
    paper = make_env(["scenario=k3", "time.n_slots=6", "env.batch_size=2"], plan=plan)
    own = make_env(
        ["scenario=k3", "time.n_slots=6", "env.batch_size=2", "env.tms_state=own_and_mean"], plan=plan
    )
    check_env_specs(own, seed=1)
    td_paper, td_own = paper.reset(seed=4), own.reset(seed=4)
    for _ in range(3):
        obs_paper, obs_own = td_paper["cs", "tms_observation"], td_own["cs", "tms_observation"]
        assert obs_own.shape[-1] == obs_paper.shape[-1] + 1
        assert torch.equal(obs_own[..., 0], td_own["cs", "observation"][..., 0])
        assert torch.equal(obs_own[..., 1:], obs_paper)
        td_paper = observation_policy(paper, td_paper)  # the same actions in both: same dynamics
        for key in (("cs", "action"), ("cs", "tms_action"), ("ncs", "action")):
            td_own[key] = td_paper[key]
        td_paper, td_own = paper.step(td_paper)["next"], own.step(td_own)["next"]


@pytest.mark.parametrize("structure", ["hierarchical", "flat"])
def test_reset_with_the_same_seed_repeats_the_episode(structure):
    env = env_for("k2", 8, "burst", structure, batch=2, load=4.0, ncs_storage_gbit=6.0)
    first = run_episode(env, env.reset(seed=11))
    again = run_episode(env, env.reset(seed=11))
    for slot, (a, b) in enumerate(zip(first, again, strict=True)):
        assert_same_td(a, b, f"slot {slot}")
    env.set_seed(11)
    via_set_seed = run_episode(env, env.reset())
    for slot, (a, b) in enumerate(zip(first, via_set_seed, strict=True)):
        assert_same_td(a, b, f"set_seed, slot {slot}")
    other = run_episode(env, env.reset(seed=12))
    assert not torch.equal(other[-1]["metrics", "generated"], first[-1]["metrics", "generated"])
    # each batch entry draws its own missions
    assert not torch.equal(first[-1]["metrics", "generated"][0], first[-1]["metrics", "generated"][1])


def test_partial_reset_leaves_the_other_entries_untouched():
    """TorchRL's ``_reset`` mask resets some entries; the others go on as if nothing had happened.

    Bug pinned down: ``CmsEnv._reset`` collects the current slot's missions for every entry, so the entries
    not reset collect their slot a second time.
    """
    reset_one = env_for("k2", 8, "common", "flat", batch=2, load=2.0)
    control = env_for("k2", 8, "common", "flat", batch=2, load=2.0)
    td, ref = reset_one.reset(), control.reset()
    for _ in range(3):
        td = reset_one.step(observation_policy(reset_one, td))["next"]
        ref = control.step(observation_policy(control, ref))["next"]
    free = reset_one.plan.n_sats
    stored_before = int((reset_one.state["holder"][1] < free).sum())
    td.set("_reset", torch.tensor([[True], [False]]))
    td = reset_one.reset(td)
    assert reset_one.state["t"].tolist() == [0, 3]
    assert int((reset_one.state["holder"][1] < free).sum()) == stored_before, (
        "entry 1 collected its slot again"
    )
    for slot in range(3, 8):
        assert_same_td(td[1:2].exclude("_reset"), ref[1:2], f"entry 1 at slot {slot}")
        td = reset_one.step(observation_policy(reset_one, td))["next"]
        ref = control.step(observation_policy(control, ref))["next"]


def test_a_partial_reset_that_grows_the_buffer_keeps_every_mission_accounted_for():
    """An entry reset onto missions that need a wider buffer grows it (``CmsEnv._resized``) under the entry
    that goes on; the new columns are free entries, which must never be taken for expiring missions.

    Bug pinned down: new columns filled with deadline 0 expire again every slot (``expired`` inflated, the
    conservation law broken)."""
    env = env_for("k2", 8, "common", "flat", batch=2)
    n = env.plan.n_sats
    few = {
        "created": torch.tensor([0, 1, 2]),
        "origin": torch.tensor([0, 1, 2]),
        "cls": torch.zeros(3, dtype=torch.long),
    }
    env.script_missions([few, few])
    td = env.reset()
    width = env.state["holder"].shape[1]
    for _ in range(2):
        td = env.step(observation_policy(env, td))["next"]
    many = {
        "created": torch.arange(120) % 3,
        "origin": torch.arange(120) % n,
        "cls": torch.zeros(120, dtype=torch.long),
    }
    env.script_missions([many, few])
    td.set("_reset", torch.tensor([[True], [False]]))
    td = env.reset(td)
    assert env.state["holder"].shape[1] > width + 40, "the buffer did not grow"
    assert env.state["t"].tolist() == [0, 2]
    for _ in range(5):
        assert_resources_within_bounds(env)
        td = env.step(observation_policy(env, td))["next"]
        assert_conserved(td["metrics"], env.state)
    assert int(td["metrics", "generated"][0]) == 120


@pytest.mark.parametrize("structure", ["hierarchical", "flat"])
def test_rollouts_hand_out_ordinary_tensors_that_autograd_accepts(structure):
    """The simulator's state is advanced under ``torch.inference_mode``; nothing it hands out may be an
    inference tensor, or a loss over a stored rollout could not backpropagate (and the state stays its own:
    it cannot be written outside inference mode)."""
    env = env_for("k2", 6, "common", structure, batch=2)
    first = env.reset()
    rollout = env.rollout(4, env.rand_action, tensordict=first, auto_reset=False)
    for td in (first, rollout):
        leaves = [key for key, value in td.items(True, True) if value.is_inference()]
        assert leaves == [], f"inference tensors handed out: {leaves}"
    obs = rollout["next", "cs", "observation"]
    weight = torch.ones(obs.shape[-1], requires_grad=True)
    reward = rollout["next", "cs", "reward"]
    ((obs * weight).sum() + reward.sum() * 0).backward()  # the observation is saved for backward
    assert weight.grad is not None and float(weight.grad.abs().sum()) > 0
    assert env.state["battery_j"].is_inference()
    with pytest.raises(RuntimeError, match="[Ii]nference"):
        env.state["battery_j"][0, 0] = 0.0


@pytest.mark.parametrize("antennas", [None, 1])
def test_make_env_reads_the_antenna_limit_from_the_ground_config(antennas):
    value = "null" if antennas is None else str(antennas)
    env = make_env(
        ["scenario=k2", "time.n_slots=6", f"ground.antennas_per_station={value}"], plan=short_plan("k2", 6)
    )
    assert env.antennas == antennas


# ---------------------------------------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def hier_env() -> CmsEnv:
    return env_for("k2", 6, structure="hierarchical", batch=2)


def first_masked(mask: torch.Tensor) -> tuple[int, int, int] | None:
    hits = torch.nonzero(~mask)
    return None if hits.numel() == 0 else tuple(int(x) for x in hits[0])


@pytest.mark.parametrize("group, name", [("cs", "action"), ("ncs", "action"), ("cs", "tms_action")])
def test_out_of_range_and_masked_actions_raise_naming_the_key(hier_env, group, name):
    env = hier_env
    key = rf"\('{group}', '{name}'\)"
    td = env.rand_action(env.reset())
    size = td[group, f"{name}_mask"].shape[-1]
    for bad in (size, -1):
        wrong = td.clone()
        wrong[group, name][0, 0] = bad
        with pytest.raises(ValueError, match=key + r"\[0, 0\] = -?\d+ is outside"):
            env.step(wrong)
    hit = first_masked(td[group, f"{name}_mask"])
    assert hit is not None, "the k2 slot-0 masks should rule some action out"
    b, a, action = hit
    wrong = td.clone()
    wrong[group, name][b, a] = action
    with pytest.raises(ValueError, match=key + rf"\[{b}, {a}\] = {action} is masked"):
        env.step(wrong)
    # a failed step changes nothing: the original actions still step
    assert int(env.state["t"][0]) == 0
    env.step(td)


def test_wrong_action_shapes_raise(hier_env):
    env = hier_env
    td = env.rand_action(env.reset())
    n_cs = len(env.group_map["cs"])
    wrong = TensorDict(
        {
            "cs": {
                "action": torch.zeros(2, n_cs + 1, dtype=torch.long),
                "tms_action": td["cs", "tms_action"].clone(),
            },
            "ncs": {"action": td["ncs", "action"].clone()},
        },
        batch_size=[2],
    )
    expected = rf"\('cs', 'action'\) has shape \(2, {n_cs + 1}\); expected \(2, {n_cs}\)"
    with pytest.raises(ValueError, match=expected):
        env.step(wrong)
    trailing = TensorDict(
        {
            "cs": {
                "action": td["cs", "action"][..., None].clone(),
                "tms_action": td["cs", "tms_action"].clone(),
            },
            "ncs": {"action": td["ncs", "action"].clone()},
        },
        batch_size=[2],
    )
    with pytest.raises(ValueError, match=r"\('cs', 'action'\) has shape"):
        env.step(trailing)
    missing = TensorDict(
        {"cs": {"action": td["cs", "action"].clone()}, "ncs": {"action": td["ncs", "action"].clone()}},
        batch_size=[2],
    )
    with pytest.raises(KeyError, match="tms_action"):
        env.step(missing)
    with pytest.raises(RuntimeError, match="shape"):  # TorchRL's own batch-size check comes first
        env.step(td[:1])


def test_unchecked_actions_skip_the_mask_check():
    env = env_for("k2", 6, structure="flat", check_actions=False)
    td = env.reset()
    hit = first_masked(td["cs", "action_mask"])
    b, a, action = hit
    td = env.rand_action(td)
    td["cs", "action"][b, a] = action
    env.step(td)  # trusted: no check, no error


@pytest.mark.parametrize("action", [-1, 99])
def test_unchecked_out_of_range_actions_still_raise(action):
    """Unchecked actions skip the mask check, but one outside the action set must not be read as another
    satellite's or slot's table entry by the step's flat lookups."""
    env = env_for("k2", 6, structure="flat", check_actions=False)
    td = env.rand_action(env.reset())
    td["cs", "action"][0, 0] = action
    with pytest.raises(ValueError, match="outside"):
        env.step(td)


@pytest.mark.parametrize(
    "override, key",
    [
        ("mode.burst.share=1.5", "mode.burst.share"),
        ("mode.burst.share=-0.1", "mode.burst.share"),
        ("mode.burst.rate_per_sat_slot=-0.1", "mode.burst.rate_per_sat_slot"),
        ("resources.ncs_storage_gbit=-1", "resources.ncs_storage_gbit"),
        ("resources.cs_storage_gbit=0", "resources.cs_storage_gbit"),
        ("resources.ncs_battery_kj=-5", "resources.ncs_battery_kj"),
        ("resources.rx_power_w=-1", "resources.rx_power_w"),
        ("resources.depth_of_discharge=1.5", "resources.depth_of_discharge"),
        ("env.batch_size=0", "env.batch_size"),
        ("env.action_structure=greedy", "env.action_structure"),
        ("env.tms_state=median", "env.tms_state"),
        ("env.reward=greedy", "env.reward"),
    ],
)
def test_bad_env_config_raises_config_error_naming_the_key(override, key):
    plan = short_plan("k2", 6)
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        make_env(["scenario=k2", "time.n_slots=6", "mode=burst", override], plan=plan)


def test_burst_rate_above_the_mode_1_total_raises():
    with pytest.raises(ConfigError, match=r"mode\.burst\.rate_per_sat_slot"):
        make_env(
            ["scenario=k2", "time.n_slots=6", "mode=burst", "mode.burst.rate_per_sat_slot=50"],
            plan=short_plan("k2", 6),
        )


@pytest.mark.parametrize(
    "override, key",
    [
        ("sgl.fixed_rate_mbps=-60", "sgl.fixed_rate_mbps"),
        ("links.min_rate_mbps=-1", "links.min_rate_mbps"),
        ("time.n_slots=0", "time.n_slots"),
    ],
)
def test_bad_plan_config_raises_config_error_naming_the_key(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        plan_config(compose(["scenario=k2", override]))


def test_script_missions_rejects_bad_missions(hier_env):
    env = hier_env
    with pytest.raises(ValueError, match="one mission set per batch entry"):
        env.script_missions([{"created": [0], "origin": [0], "cls": [0]}])
    for bad in (
        {"created": [env.plan.n_slots], "origin": [0], "cls": [0]},
        {"created": [0], "origin": [env.plan.n_sats], "cls": [0]},
        {"created": [0], "origin": [0], "cls": [len(env.classes)]},
    ):
        with pytest.raises(ValueError, match="must lie in"):
            env.script_missions([bad, bad])


def test_team_reward_is_the_delivered_volume_per_satellite_shared_by_all():
    """Direct-only (no relay, so nothing is rejected): the team reward summed over the episode is the
    delivered volume / (N x scale), the same for every agent."""
    plan = short_plan("k2", 12)
    env = make_env(
        ["scenario=k2", "time.n_slots=12", "algorithm=ncms", "env.batch_size=2", "env.reward=team"], plan=plan
    )
    volume = {}  # Mode 1: common missions only, one volume per origin domain
    for c in env.classes:
        if not c.burst:
            assert volume.setdefault(c.domain, c.volume_gbit) == c.volume_gbit
    per_domain = torch.tensor([volume[k] for k in range(env.plan.n_domains)], dtype=torch.float64)
    td = env.reset(seed=2)
    total = torch.zeros(2, dtype=torch.float64)
    for _ in range(12):
        td = env.step(observation_policy(env, td))["next"]
        rewards = torch.cat((td["cs", "reward"], td["ncs", "reward"]), 1)[..., 0]
        assert torch.equal(rewards, rewards[:, :1].expand_as(rewards)), "agents got different team rewards"
        assert bool((rewards.abs() < 2).all()), "no clipping expected at this load"
        total += rewards[:, 0].double()
    delivered = (td["metrics", "completed_by_origin"].double() * per_domain).sum(-1)
    expected = delivered / (env.plan.n_sats * env.setup.env.reward_scale_gbit)
    assert torch.allclose(total, expected, rtol=1e-5)
