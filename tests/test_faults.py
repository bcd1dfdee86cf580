"""Faults beyond the paper (hicms.env.faults, conf/faults/): the two-state processes, the realized links the
env steps on (a failed link masked and sending nothing, a faded SGL's reduced capacity, a station outage,
safe mode), conservation under faults, CGR replanning around a failed hop, and a fault-free default."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tiny_scenarios import (  # noqa: F401 (one_intra_op_thread: autouse fixture)
    DOWN,
    HOLD,
    IDL,
    IDL_EDGE,
    ISL,
    ISL_EDGE,
    N_SATS,
    TinyDomain,
    advance,
    held,
    metric,
    missions,
    one_intra_op_thread,
    stored_gbit,
    tiny_env,
    tiny_plan,
)

from hicms.algorithms.cgr import CgrPolicy
from hicms.bound import BoundConfig, episode_bound
from hicms.config import ConfigError, compose, env_setup, shipped
from hicms.env.cms_env import env_from_config
from hicms.env.faults import EpisodeFaults, draw_faults, onset_and_end, two_state
from hicms.experiment.identity import job_identity


def faults(n_slots: int, link_down=(), station_down=(), safe_mode=(), rain=()) -> EpisodeFaults:
    """One episode's faults on the tiny scenario (2 links, 1 station, 3 satellites) from (slot, element)s."""

    def table(width, cells):
        out = torch.zeros(n_slots, width, dtype=torch.bool)
        for t, i in cells:
            out[t, i] = True
        return out

    return EpisodeFaults(
        table(2, link_down), table(1, station_down), table(N_SATS, safe_mode), table(1, rain)
    )


def conserved(td) -> bool:
    m = td["metrics"]
    return bool((m["generated"] == m["completed"] + m["expired"] + m["dropped"] + m["stored"]).all())


# ----------------------------------------------------------------------------- the processes
def test_two_state_chains_follow_their_probabilities():
    rng = np.random.default_rng(0)
    assert not two_state(rng, (50, 4), 0.0, 0.5).any()  # no onset: never faulted
    alternating = two_state(rng, (6, 3), 1.0, 1.0)  # every fault starts and ends at once: on, off, on ...
    assert (alternating[1:] != alternating[:-1]).all()
    chains = two_state(np.random.default_rng(1), (400, 4000), 0.02, 0.1)
    # stationary share onset / (onset + end) = 1/6 in every slot, slot 0 included; spells last 1/end = 10
    assert abs(chains.mean() - 1 / 6) < 0.005 and abs(chains[0].mean() - 1 / 6) < 0.02
    starts = (chains[1:] & ~chains[:-1]).sum()
    assert abs(chains[1:].sum() / starts - 10.0) < 0.4


def test_the_presets_fault_shares_are_the_ones_their_files_state():
    """conf/faults/heavy.yaml: at 100 s slots an ISL is down 11 %, an IDL 25 %, a station 14 %, a satellite in
    safe mode 1.4 %, rain 10 % of the time; light: rain 2 %."""
    heavy = env_setup(compose(["faults=heavy"])).faults
    light = env_setup(compose(["faults=light"])).faults

    def share(mean_fault_min, mean_between_h, intensity=1.0):
        onset, end = onset_and_end(mean_fault_min * 60, mean_between_h * 3600, 100.0, intensity)
        return onset / (onset + end)

    got = [
        share(o.mean_down_min, o.mean_up_h) for o in (heavy.isl, heavy.idl, heavy.station, heavy.safe_mode)
    ]
    assert [round(x, 3) for x in got] == [0.111, 0.25, 0.143, 0.014]
    assert round(share(heavy.rain.mean_rain_min, heavy.rain.mean_clear_h), 3) == 0.1
    assert round(share(light.rain.mean_rain_min, light.rain.mean_clear_h), 3) == 0.02
    # intensity scales the onsets: half the onset rate of a fault lasting 15 min every 2 h
    assert onset_and_end(900, 7200, 100.0, 0.5) == (100 / 7200 * 0.5, 100 / 900)


def test_fault_draws_are_their_episode_s_and_leave_the_missions_alone():
    cfg = compose(["scenario=k2", "time.n_slots=24", "faults=heavy", "algorithm=ncms"])
    env = env_from_config(cfg, batch_size=2, seed=5)
    env.reset()
    again = env_from_config(cfg, plan=env.plan, batch_size=2, seed=5)
    again.reset()
    assert torch.equal(env.links.feasible, again.links.feasible)  # the same episode meets the same faults
    assert not torch.equal(env.links.feasible[0], env.links.feasible[1])  # each episode its own
    clear = env_from_config(
        compose(["scenario=k2", "time.n_slots=24", "algorithm=ncms"]), plan=env.plan, batch_size=2, seed=5
    )
    clear.reset()
    assert torch.equal(env.missions["origin"], clear.missions["origin"])  # the faults' own stream
    assert torch.equal(env.missions["created"], clear.missions["created"])
    one = draw_faults(env.setup.faults, env.plan, int(env.episode_seeds[1]))
    assert torch.equal(
        one.link_down, draw_faults(env.setup.faults, env.plan, int(env.episode_seeds[1])).link_down
    )
    realized = env.links.feasible[1, ..., :-1]
    assert bool((realized <= env.tables.feasible[..., :-1]).all()) and bool(
        (realized < env.tables.feasible[..., :-1]).any()
    )


# ----------------------------------------------------------------------------- the realized links
def test_a_failed_link_is_masked_sends_nothing_and_comes_back():
    """The ISL 0-1 is feasible in slots 0-2 and down in slot 1. Satellite 1 (an NCS, no station) holds two
    1-Gbit missions: in slot 1 its mask offers only hold, and an ISL action forced past the check sends
    nothing (no rejection either); in slot 2 the link is back and both go."""
    plan = tiny_plan(3, isl=True)
    env, td = tiny_env(plan, missions((2, 0, 1, 0)), check_actions=False)
    env.script_faults([faults(3, link_down=[(1, ISL_EDGE)])])
    td = env.reset()
    assert td["ncs", "action_mask"][0, 0].tolist() == [False, False, True, False, False, False]
    td = advance(env, td, [HOLD, HOLD, HOLD])
    assert td["ncs", "action_mask"][0, 0].tolist() == [False, False, False, False, False, True]
    assert td["cs", "action_mask"][0, 0, ISL].item() is False
    td = advance(env, td, [HOLD, ISL, HOLD])  # over the failed link
    assert stored_gbit(env) == [0.0, 2.0, 0.0] and conserved(td)
    assert td["ncs", "reward"][0, 0, 0].item() == 0.0
    assert td["ncs", "action_mask"][0, 0].tolist() == [False, False, True, False, False, False]
    td = advance(env, td, [HOLD, ISL, HOLD])
    assert stored_gbit(env) == [2.0, 0.0, 0.0] and conserved(td)


def test_a_faded_sgl_sends_its_reduced_capacity():
    """60 Mbps over a 100 s slot is 6 Gbit; in rain (rate factor 0.5, the none preset's) 3 Gbit: of ten 1-Gbit
    missions satellite 0 downlinks 3 in the rainy slot 0 and 6 in the clear slot 1."""
    plan = tiny_plan(2, visible=[True, False, False], sgl_rate_mbps=60.0)
    env, _ = tiny_env(plan, missions((10, 0, 0, 0)))
    env.script_faults([faults(2, rain=[(0, 0)])])
    td = env.reset()
    assert env.links.rate_mbps[0, :, 0, DOWN].tolist() == [30.0, 60.0]
    td = advance(env, td, [DOWN, HOLD, HOLD])
    assert metric(td, "completed") == 3 and stored_gbit(env) == [7.0, 0.0, 0.0]
    td = advance(env, td, [DOWN, HOLD, HOLD])
    assert metric(td, "completed") == 9 and conserved(td)


def test_a_station_outage_masks_the_downlink_and_zeroes_the_observed_sgl():
    plan = tiny_plan(2, visible=[True, True, False], idl=True)
    env, _ = tiny_env(plan, missions((1, 0, 0, 0)))
    env.script_faults([faults(2, station_down=[(0, 0)])])
    td = env.reset()
    # slot 0: the station is down: no downlink for satellite 0 (the IDL remains), none for satellite 1
    assert td["cs", "action_mask"][0, 0].tolist() == [False, False, False, False, False, True, False]
    assert td["ncs", "action_mask"][0, 0].tolist() == [False, False, False, False, False, True]
    assert td["cs", "observation"][0, 0, 2, 0].item() == 0.0  # Ce~, the SGL rate feature
    td = advance(env, td, [IDL, HOLD, IDL])
    assert (
        td["cs", "action_mask"][0, 0, DOWN].item() is True and td["cs", "observation"][0, 0, 2, 0].item() > 0
    )


def test_safe_mode_takes_every_link_of_a_satellite_down_and_keeps_its_missions():
    plan = tiny_plan(2, visible=[True, True, True], isl=True, idl=True)
    env, _ = tiny_env(plan, missions((2, 0, 0, 0), (1, 0, 1, 0)))
    env.script_faults([faults(2, safe_mode=[(0, 0)])])
    td = env.reset()
    # satellite 0 in safe mode: hold only; satellite 2 (the second CS) loses its IDL to it, satellite 1 (the
    # NCS) its ISL
    assert td["cs", "action_mask"][0, 0].tolist() == [False] * 6 + [True]
    assert td["cs", "action_mask"][0, 1].tolist() == [True] + [False] * 6
    assert td["ncs", "action_mask"][0, 0].tolist() == [True, False, False, False, False, False]
    td = advance(env, td, [HOLD, DOWN, DOWN])
    assert stored_gbit(env) == [2.0, 0.0, 0.0] and [h[0] for h in held(env)] == [0, 0]
    td = advance(env, td, [DOWN, DOWN, DOWN])
    assert metric(td, "completed") == 3 and conserved(td)


def test_script_faults_checks_its_shapes():
    env, _ = tiny_env(tiny_plan(2), missions((1, 0, 0, 0)))
    with pytest.raises(ValueError, match="one fault set per batch entry"):
        env.script_faults([faults(2), faults(2)])
    bad = faults(2)
    bad.link_down = torch.zeros(2, 3, dtype=torch.bool)
    with pytest.raises(ValueError, match=r"entry 0's link_down has shape \(2, 3\); expected \(2, 2\)"):
        env.script_faults([bad])


# ----------------------------------------------------------------------------- schedulers under faults
def test_cgr_replans_around_a_failed_hop():
    """Satellite 0 holds a mission and sees no station; in slot 1 satellites 1 and 2 do. Over the nominal
    plan the ISL to 1 and the IDL to 2 both deliver in slot 1 with two hops, and the tie goes to the ISL (the
    lower choice). With the ISL down in slot 0, CGR sends over the IDL and the mission is delivered by 2."""
    plan = tiny_plan(
        2, visible=[[False, False, False], [False, True, True]], isl=[True, False], idl=[True, False]
    )
    env, _ = tiny_env(plan, missions((1, 0, 0, 0)))
    policy = CgrPolicy(env)
    assert int(policy.cs_action[0, 0]) == ISL
    env.script_faults([faults(2, link_down=[(0, ISL_EDGE)])])
    policy = CgrPolicy(env)  # it knows the nominal plan; the faults it meets only through the masks
    td = env.reset()
    td = env.step(policy(td))["next"]
    assert held(env)[0][0] == 2
    td = env.step(policy(td))["next"]
    assert metric(td, "completed_by_deliverer") == [0, 1] and conserved(td)


def test_cgr_and_a_random_policy_conserve_missions_under_heavy_faults():
    cfg = compose(["scenario=k2", "algorithm=cgr", "faults=heavy", "env.check_actions=true"])
    env = env_from_config(cfg, batch_size=2, seed=3)
    with torch.no_grad():
        td = env.rollout(env.plan.n_slots, CgrPolicy(env), break_when_any_done=False)  # raises if masked
    m = td["next", "metrics"]
    assert torch.equal(m["generated"], m["completed"] + m["expired"] + m["dropped"] + m["stored"])
    clear = env_from_config(compose(["scenario=k2", "algorithm=cgr"]), plan=env.plan, batch_size=2, seed=3)
    with torch.no_grad():
        ref = clear.rollout(clear.plan.n_slots, CgrPolicy(clear), break_when_any_done=False)
    assert torch.equal(ref["next", "metrics", "generated"], m["generated"])
    assert (m["completed"][:, -1] < ref["next", "metrics", "completed"][:, -1]).all()


@pytest.mark.parametrize(
    ("episode", "optimum"),
    [({}, 5), ({"link_down": [(0, IDL_EDGE)]}, 0), ({"rain": [(1, 0)]}, 3)],
    ids=["nominal", "idl_down", "rain"],
)
def test_the_bound_solves_on_the_realized_plan(episode, optimum):
    """Five 1-Gbit missions at satellite 0 (3-slot survival) reach a station only over the IDL in slot 0 and
    satellite 2's downlink in slot 1 (60 Mbps: 6 Gbit); with the IDL down in slot 0 none can, in rain at slot
    1 (rate halved) three. The bound knows the faults; CGR, which does not, completes no more."""
    plan = tiny_plan(
        4,
        visible=[[False] * 3, [False, False, True], [False] * 3, [False, True, False]],
        isl=True,
        idl=True,
        d1=TinyDomain("CM", volume_gbit=1.0, survival_slots=3),
    )
    env, _ = tiny_env(plan, missions((5, 0, 0, 0)))
    env.script_faults([faults(4, **episode)])
    env.reset()
    for method in ("paths", "arcs"):
        bound = episode_bound(env, shipped(BoundConfig, "config.yaml", "bound", method=method))[
            "bound_completed"
        ]
        assert bound == pytest.approx(optimum, abs=1e-6), method
    td = env.reset()
    policy = CgrPolicy(env)
    with torch.no_grad():
        for _ in range(plan.n_slots):
            td = env.step(policy(td))["next"]
    assert int(td["metrics", "completed"][0]) <= optimum


# ----------------------------------------------------------------------------- configuration
def test_no_faults_is_the_fault_free_network_and_its_identity():
    default = compose(["algorithm=hicms"])
    for overrides in (
        ["faults=none"],
        ["faults=heavy", "faults.intensity=0"],
        ["faults.isl.mean_down_min=5"],
    ):
        cfg = compose(["algorithm=hicms", *overrides])
        assert not env_setup(cfg).faults.active
        assert job_identity(cfg) == job_identity(default)
    env = env_from_config(compose(["scenario=k2", "time.n_slots=4", "faults=heavy", "faults.intensity=0"]))
    assert env.faults is None
    assert job_identity(compose(["algorithm=hicms", "faults=light"])) != job_identity(default)
    light = job_identity(compose(["algorithm=hicms", "faults=light"]))
    assert light != job_identity(compose(["algorithm=hicms", "faults=light", "faults.intensity=0.5"]))


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("faults.intensity=-1", "faults.intensity=-1.0: must be >= 0"),
        ("faults.rain.rate_factor=0", "faults.rain.rate_factor=0.0: must lie in (0, 1]"),
        ("faults.isl.mean_down_min=0", "faults.isl.mean_down_min=0.0: must be > 0 minutes"),
        ("faults.safe_mode.mean_up_h=-2", "faults.safe_mode.mean_up_h=-2.0: must be >= 0"),
        ("+faults.isl.mtbf=3", "faults.isl.mtbf: unknown key"),
    ],
)
def test_bad_fault_settings_name_the_key(override, message):
    with pytest.raises(ConfigError) as info:
        env_setup(compose([override]))
    assert message in str(info.value)


def test_fault_means_must_fit_the_slot_length():
    """heavy at time.slot_s=100: the IDLs fail every hour on average, so a slot starts a fault with
    probability intensity x 100 / 3600, a probability up to intensity 36; an outage is at least one slot."""
    from hicms.config import plan_config

    def check(*overrides):
        cfg = compose(["faults=heavy", *overrides])
        env_setup(cfg).faults.check_slot_length(plan_config(cfg).time.slot_s)

    check("faults.intensity=36", "faults.isl.mean_down_min=1.6667")
    check("faults.intensity=100", "faults.isl.mean_up_h=0", "faults.idl.mean_up_h=0")  # rain, 9 h: 324
    check("faults.intensity=0", "faults.isl.mean_down_min=0.5")  # no faults: nothing is drawn
    with pytest.raises(
        ConfigError, match=r"^faults.intensity=36.5: must be <= 36: with faults.idl.mean_up_h=1 h "
    ):
        check("faults.intensity=36.5")
    with pytest.raises(ConfigError, match=r"^faults.isl.mean_down_min=1.0: must be at least one slot \(time"):
        check("faults.isl.mean_down_min=1")
    with pytest.raises(ConfigError, match=r"^faults.rain.mean_rain_min=1.0: must be at least one slot"):
        check("faults.rain.mean_rain_min=1")
    check("faults.rain.mean_rain_min=1", "faults.rain.mean_clear_h=0")  # it never rains
    with pytest.raises(ConfigError, match=r"^faults.intensity=40.0: must be <= 36"):
        env_from_config(compose(["faults=heavy", "faults.intensity=40"]))


def test_cgr_that_knows_the_stations_plans_without_those_down_now():
    """``algorithm=cgr_station``: each slot's choices are CGR's replanned step towards the earliest-delivery
    routes of the nominal plan without the contacts of the stations down in that slot, the dynamic program
    run whole on those tables (the reference); it differs from CGR somewhere, and without faults it is CGR."""
    import dataclasses

    from hicms.env.routes import earliest_delivery, route_step

    cfg = compose(["scenario=k2", "algorithm=cgr_station", "faults=heavy", "env.check_actions=true"])
    env = env_from_config(cfg, batch_size=2, seed=3)
    knowing, plain = CgrPolicy(env, knows_stations=True), CgrPolicy(env)
    target = env.tables.choice_target.clamp_min(0)
    differs = False
    with torch.no_grad():
        for slot in range(2 * env.plan.n_slots):  # two episodes: the second plans again from slot 0
            if slot % env.plan.n_slots == 0:
                td = env.reset()
            t = env.state["t"].clone()
            ours = knowing(td.clone())
            differs |= not torch.equal(ours["cs", "action"], plain(td.clone())["cs", "action"])
            for b in range(2):
                up = env.station_up[b, int(t[b])]
                feasible = env.tables.feasible.clone()
                feasible[..., 0] = (env.plan.sgl_visible & up).any(-1)
                keys = earliest_delivery(dataclasses.replace(env.tables, feasible=feasible), wait="idle").key
                mask = torch.zeros_like(env.tables.feasible[0])
                mask[env.tables.cs_index, :-1] = td["cs", "action_mask"][b, :, :-1]
                mask[env.tables.ncs_index, :5] = td["ncs", "action_mask"][b, :, :-1]
                _, choice = route_step(
                    mask, keys[int(t[b]) + 1], int(t[b]), target, knowing.routes.span, "idle"
                )
                assert torch.equal(ours["cs", "action"][b], choice[env.tables.cs_index])
                ncs = torch.where(
                    choice[env.tables.ncs_index] == mask.shape[-1] - 1, 5, choice[env.tables.ncs_index]
                )
                assert torch.equal(ours["ncs", "action"][b], ncs)
            td = env.step(ours)["next"]
    assert differs
    m = td["metrics"]
    assert torch.equal(m["generated"], m["completed"] + m["expired"] + m["dropped"] + m["stored"])
    clear = env_from_config(compose(["scenario=k2", "algorithm=cgr_station"]), plan=env.plan, batch_size=1)
    assert not CgrPolicy(clear, knows_stations=True).knows_stations
