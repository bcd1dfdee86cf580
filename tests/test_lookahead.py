"""``env.observation=lookahead`` (beyond the paper): every entity of an observation also shows the slots to
its next station contact in the contact plan, in units of the longest mission survival; under faults it stays
the plan's (what a scheduler knows in advance, as CGR does), so a contact that fails shows as a contact due
now with no SGL rate."""

from __future__ import annotations

import torch
from tiny_scenarios import (  # noqa: F401 (one_intra_op_thread: autouse fixture)
    DOWN,
    HOLD,
    advance,
    one_intra_op_thread,
    tiny_env,
    tiny_plan,
)

from hicms.algorithms import agent_for
from hicms.algorithms.cgr import CgrPolicy
from hicms.config import compose
from hicms.env.cms_env import env_for
from hicms.env.faults import EpisodeFaults
from hicms.env.tables import slots_to_next
from hicms.run_config import check_run

LOOKAHEAD = 4  # the fifth feature row


def test_slots_to_the_next_visible_slot():
    visible = torch.tensor([[0, 1, 0], [1, 0, 0], [0, 0, 0], [0, 1, 0]], dtype=torch.bool)
    # column 0: in view at slot 1 only; column 1 at slots 0 and 3; column 2 never (T = 4)
    assert slots_to_next(visible).T.tolist() == [[1, 0, 4, 4], [0, 2, 1, 0], [4, 4, 4, 4]]


def test_the_lookahead_row_shows_each_entitys_next_contact_and_the_paper_rows_stay():
    # satellite 0 (a CS) sees the station in slot 2, satellite 1 (the NCS) in slot 0, satellite 2 never
    visible = [[False, True, False], [False, False, False], [True, False, False], [False, False, False]]
    plan = tiny_plan(4, visible=visible)
    env, td = tiny_env(plan, {"created": [], "origin": [], "cls": []}, observation="lookahead")
    paper, td_paper = tiny_env(plan, {"created": [], "origin": [], "cls": []})
    assert env.tables.max_survival == 10
    # next contact of satellites 0, 1, 2 from slot 0: 2, 0 and none (T = 4 slots), over 10 slots of survival;
    # the CSs' flat entities are [self, ISL relays 1-4, IDL partner], absent relays 0
    assert torch.allclose(td["cs", "observation"][0, :, LOOKAHEAD], torch.tensor(
        [[0.2, 0.0, 0.0, 0.0, 0.0, 0.4], [0.4, 0.0, 0.0, 0.0, 0.0, 0.2]]
    ))  # fmt: skip
    assert torch.allclose(td["ncs", "observation"][0, 0, LOOKAHEAD], torch.tensor([0.0, 0.0, 0.2, 0.0, 0.0]))
    for slot, choices in enumerate(([HOLD, DOWN, HOLD], [HOLD, HOLD, HOLD], [DOWN, HOLD, HOLD])):
        for group in ("cs", "ncs"):
            assert torch.equal(td[group, "observation"][..., :LOOKAHEAD, :], td_paper[group, "observation"])
        expected = [[2, 0, 4], [1, 4, 4], [0, 4, 4]][slot][0] / 10
        assert td["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(expected).item()
        td, td_paper = advance(env, td, choices), advance(paper, td_paper, choices)


def test_under_faults_the_lookahead_is_the_plans_so_a_failed_contact_shows():
    plan = tiny_plan(3, visible=[[False, False, False], [False, False, False], [True, False, False]])
    env, _ = tiny_env(plan, {"created": [], "origin": [], "cls": []}, observation="lookahead")
    down = torch.zeros(3, 1, dtype=torch.bool)
    down[2, 0] = True  # the station is down in slot 2, satellite 0's only contact
    calm = {"links": torch.zeros(3, 2, dtype=torch.bool), "safe": torch.zeros(3, 3, dtype=torch.bool)}
    env.script_faults([EpisodeFaults(calm["links"], down, calm["safe"], torch.zeros(3, 1, dtype=torch.bool))])
    td = env.reset()
    assert td["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(0.2).item()
    td = advance(env, advance(env, td, [HOLD, HOLD, HOLD]), [HOLD, HOLD, HOLD])
    # slot 2: the contact is due (lookahead 0) and the station is down (no downlink, Ce~ 0)
    assert td["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == 0.0
    assert td["cs", "observation"][0, 0, 2, 0].item() == 0.0
    assert td["cs", "action_mask"][0, 0, DOWN].item() is False


def test_the_learned_networks_take_a_branch_per_feature():
    cfg = compose(["scenario=k2", "time.n_slots=4", "algorithm.minibatch_slots=4", "+variant=lookahead"])
    run = check_run(cfg, "train")
    env = env_for(run.plan, run.env, None, "cpu", 0, batch_size=1)
    learner = agent_for(run.algorithm, env, 0).learner
    for stage_learner in learner.learners.values():
        assert stage_learner.stage.n_features == 5
        for net in (stage_learner.actor.module[0].module, stage_learner.critic.module):
            assert (
                net.branches.weight.shape[1] == 5
                and net.joint.weight.shape[-2] == 5 * run.algorithm.a2c.branch_width
            )
    td = learner.policy(env.reset())
    assert td["cs", "observation"].shape[-2] == 5 and td["cs", "tms_observation"].shape[-2] == 5


def test_the_station_state_row_skips_a_station_that_is_down_now():
    """``env.observation=station_state``: the slots to the plan's next contact with a station that is up in
    this slot. Satellite 0's only contact is in slot 2 and the station is down in slots 0-1: while it is
    down the row shows no contact (T = 3 slots, over 10 of survival), the plan's lookahead 2 and 1 slots;
    once it is up, the contact."""
    plan = tiny_plan(3, visible=[[False, False, False], [False, False, False], [True, False, False]])
    env, _ = tiny_env(plan, {"created": [], "origin": [], "cls": []}, observation="station_state")
    down = torch.tensor([[True], [True], [False]])
    calm = {"links": torch.zeros(3, 2, dtype=torch.bool), "safe": torch.zeros(3, 3, dtype=torch.bool)}
    env.script_faults([EpisodeFaults(calm["links"], down, calm["safe"], torch.zeros(3, 1, dtype=torch.bool))])
    td = env.reset()
    shown = [td["cs", "observation"][0, 0, LOOKAHEAD, 0].item()]
    for _ in range(2):
        td = advance(env, td, [HOLD, HOLD, HOLD])
        shown.append(td["cs", "observation"][0, 0, LOOKAHEAD, 0].item())
    assert shown == [torch.tensor(0.3).item(), torch.tensor(0.3).item(), 0.0]
    # without faults every station is up: the row is the plan's lookahead
    _, td = tiny_env(plan, {"created": [], "origin": [], "cls": []}, observation="station_state")
    assert td["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(0.2).item()


def test_the_station_state_row_is_each_satellites_nearest_contact_with_an_up_station():
    """On K = 2 under heavy faults, the row equals a loop over stations: the first slot from now with the
    satellite in view of a station that is up now; without faults, the plan's lookahead."""
    overrides = ["scenario=k2", "time.n_slots=24", "algorithm.minibatch_slots=24", "faults=heavy"]
    run = check_run(compose([*overrides, "env.observation=station_state"]), "train")
    env = env_for(run.plan, run.env, None, "cpu", 0, batch_size=2)
    policy = agent_for(run.algorithm, env, 0).learner.policy
    td = env.reset()
    assert not env._station_up[:, :4].all()  # some station is down in the slots checked
    visible = env.plan.sgl_visible  # [T, N, G]
    n_slots, n_sats, n_stations = visible.shape
    for t in range(4):
        up = env._station_up[:, t]  # [B, G]
        for b in range(2):
            expected = torch.full((n_sats,), n_slots)
            for g in range(n_stations):
                if not up[b, g]:
                    continue
                for n in range(n_sats):
                    ahead = torch.nonzero(visible[t:, n, g]).flatten()
                    if len(ahead):
                        expected[n] = min(expected[n], int(ahead[0]))
            expected = (expected / env.tables.max_survival).clamp(max=2.0)
            shown = torch.empty(n_sats)
            for g, idx in env.group_index.items():
                shown[idx] = td[g, "observation"][b, :, LOOKAHEAD, 0]
            assert torch.allclose(shown, expected)
        td = env.step(policy(td))["next"]
    nominal = check_run(compose([*overrides[:3], "env.observation=station_state"]), "train")
    lookahead = check_run(compose([*overrides[:3], "env.observation=lookahead"]), "train")
    a = env_for(nominal.plan, nominal.env, None, "cpu", 0, batch_size=1).reset()
    b = env_for(lookahead.plan, lookahead.env, None, "cpu", 0, batch_size=1).reset()
    for g in ("cs", "ncs"):
        assert torch.equal(a[g, "observation"], b[g, "observation"])


def test_every_observation_reading_has_its_features():
    from hicms.config.env import OBSERVATIONS
    from hicms.env import structures

    assert tuple(structures.FEATURES) == OBSERVATIONS


def test_the_route_row_shows_each_satellites_earliest_delivery_over_the_routes():
    """``env.observation=route``: the slots to the earliest delivery of data a satellite holds, over CGR's
    routes. Satellite 0 sees no station but its ISL reaches satellite 1, which sees the station in slot 1:
    its delivery is 1 slot away (0.1 over 10 slots of survival) where its own next contact is never (T = 2
    slots: 0.2); with the station down in slot 0 no delivery is due (as if it stayed down), and in slot 1,
    the station up again, satellite 1 delivers now."""
    plan = tiny_plan(2, visible=[[False, False, False], [False, True, False]], isl=[True, False])
    env, td = tiny_env(plan, {"created": [], "origin": [], "cls": []}, observation="route")
    lookahead, td_look = tiny_env(plan, {"created": [], "origin": [], "cls": []}, observation="lookahead")
    assert td["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(0.1).item()
    assert td_look["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(0.2).item()
    # satellite 1 cannot wait for its own contact in slot 1: the env masks hold while its ISL is up, and the
    # ISL leads to satellite 0, which sees no station (no delivery: 0.2)
    assert td["ncs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(0.2).item()
    calm = {"links": torch.zeros(2, 2, dtype=torch.bool), "safe": torch.zeros(2, 3, dtype=torch.bool)}
    down = torch.tensor([[True], [False]])
    env.script_faults([EpisodeFaults(calm["links"], down, calm["safe"], torch.zeros(2, 1, dtype=torch.bool))])
    td = env.reset()
    assert td["cs", "observation"][0, 0, LOOKAHEAD, 0].item() == torch.tensor(0.2).item()
    td = env.step(CgrPolicy(env)(td))["next"]
    assert td["ncs", "observation"][0, 0, LOOKAHEAD, 0].item() == 0.0


def test_the_route_row_is_cgrs_earliest_delivery():
    """On K = 2 without faults the row is the earliest-delivery program's slot less the current slot, the plan's
    length where none is due."""
    from hicms.env.routes import earliest_delivery

    overrides = ["scenario=k2", "time.n_slots=24", "algorithm.minibatch_slots=24", "env.observation=route"]
    run = check_run(compose(overrides), "train")
    env = env_for(run.plan, run.env, None, "cpu", 0, batch_size=1)
    policy = agent_for(run.algorithm, env, 0).learner.policy
    routes = earliest_delivery(env.tables, wait="idle")
    td = env.reset()
    n_slots = env.plan.n_slots
    assert (routes.slot[:n_slots] >= n_slots).any()  # some satellite has no delivery due: the row shows T
    for t in range(n_slots):
        ahead = torch.where(routes.slot[t] >= n_slots, n_slots, routes.slot[t] - t)
        expected = (ahead / env.tables.max_survival).clamp(max=2.0)
        for g, idx in env.group_index.items():
            assert torch.allclose(td[g, "observation"][0, :, LOOKAHEAD, 0], expected[idx])
        td = env.step(policy(td))["next"]
