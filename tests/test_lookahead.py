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
