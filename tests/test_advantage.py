"""The learner's options beyond the paper: TorchRL's GAE beside TD(0) (``algorithm.advantage``), advantage
standardisation (``algorithm.normalize_advantage``), and the store-and-forward relay credit paid to the
decision that earned it (``env.relay_credit=store_forward``)."""

from __future__ import annotations

import pytest
import torch
from conftest import SMALL
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from tiny_scenarios import one_intra_op_thread  # noqa: F401 (autouse fixture)

from hicms.algorithms import build_agent
from hicms.algorithms.a2c import (
    A2CConfig,
    MultiStageA2C,
    StageLearner,
    advantage_estimator,
    owed_credit,
    standardized,
)
from hicms.config import ConfigError, compose, plan_config, shipped
from hicms.env import make_env
from hicms.env.structures import Stage
from hicms.experiment.train import train
from hicms.models import make_policy
from hicms.network.contact_plan import build_contact_plan

# survivals of 4 and 6 slots: the store-and-forward credit has L = 5 lags, under one 6-slot window
SHORT_LIVED = [
    "scenario.domains.D1.missions.survival_slots=4",
    "scenario.domains.D2.missions.survival_slots=6",
]


def a2c(**changes) -> A2CConfig:
    """The shipped A2C settings with ``changes``, checked as the algorithm section."""
    return shipped(A2CConfig, "learner/a2c.yaml", key="algorithm", **changes)


def toy_batch(value, next_value, reward, done, terminated) -> tuple[Stage, TensorDict]:
    """A [1, T] batch of one group "g" with n agents whose critic returns its observation: ``value`` and
    ``next_value`` [T, n] are V(s) and V(s'), the rest [T, n] the step's reward and flags."""

    def agents(x, dtype=torch.float32):
        return torch.as_tensor(x, dtype=dtype)[None, ..., None]  # [1, T, n, 1]

    stage = Stage("g", "bms", 2, 1, 2, ("g", "obs"), ("g", "mask"), ("g", "action"), ("g", "reward"), None)
    batch = TensorDict(
        {
            "g": {"obs": agents(value)},
            "next": {
                "g": {
                    "obs": agents(next_value),
                    "reward": agents(reward),
                    "done": agents(done, torch.bool),
                    "terminated": agents(terminated, torch.bool),
                }
            },
        },
        batch_size=[1, len(reward)],
    )
    return stage, batch


def identity_critic(stage: Stage) -> TensorDictModule:
    return TensorDictModule(
        torch.nn.Identity(), in_keys=[stage.observation], out_keys=[stage.entry("state_value")]
    )


def test_gae_matches_a_hand_computed_case():
    """gamma 0.9, lambda 0.5, one agent over three steps: delta_t = r_t + 0.9 V(s'_t) - V(s_t) =
    1 + 0.18 - 0.5 = 0.68, 0 + 0.09 - 0.2 = -0.11, 2 + 0.27 - 0.1 = 2.17; A_2 = 2.17,
    A_1 = -0.11 + 0.45 * 2.17 = 0.8665, A_0 = 0.68 + 0.45 * 0.8665 = 1.069925; the value target is A + V.
    The second agent is terminated at step 1 (no bootstrap there, and A_1 does not look past it)."""
    stage, batch = toy_batch(
        value=[[0.5, 1.0], [0.2, 1.0], [0.1, 1.0]],
        next_value=[[0.2, 1.0], [0.1, 1.0], [0.3, 1.0]],
        reward=[[1.0, 0.0], [0.0, 1.0], [2.0, 0.0]],
        done=[[False, False], [False, True], [False, False]],
        terminated=[[False, False], [False, True], [False, False]],
    )
    cfg = a2c(gamma=0.9, advantage="gae", gae_lambda=0.5)
    advantage_estimator(stage, cfg, identity_critic(stage))(batch)
    advantage = batch["g", "bms_advantage"][0, :, :, 0]
    # agent 1: delta = (0.9 - 1 = -0.1, 1 + 0 - 1 = 0 (terminated), 0 + 0.9 - 1 = -0.1); A_2 = -0.1,
    # A_1 = 0 (the recursion stops at the termination), A_0 = -0.1 + 0.45 * 0 = -0.1
    expected = torch.tensor([[1.069925, -0.1], [0.8665, 0.0], [2.17, -0.1]])
    torch.testing.assert_close(advantage, expected, atol=1e-6, rtol=0)
    target = batch["g", "bms_value_target"][0, :, :, 0]
    expected = torch.tensor([[1.569925, 0.9], [1.0665, 1.0], [2.27, 0.9]])
    torch.testing.assert_close(target, expected, atol=1e-6, rtol=0)


def test_gae_at_lambda_zero_is_the_paper_td0_on_a_rollout(small_plan):
    """On an env rollout (agents' trailing dims, the CS BMS stage's weights), GAE(lambda=0) gives the TD(0)
    estimator's advantages and value targets for every stage; lambda 0.95 does not."""
    env = make_env(SMALL, plan=small_plan)
    learners = {}
    for name, cfg in (
        ("td0", a2c()),
        ("gae0", a2c(advantage="gae", gae_lambda=0.0)),
        ("gae", a2c(advantage="gae")),
    ):
        torch.manual_seed(0)  # the same networks for every estimator
        learners[name] = [StageLearner(s, cfg) for s in env.stages()]
    with torch.no_grad():
        policy = make_policy({lr.stage.key: lr.actor for lr in learners["td0"]})
        batch = env.rollout(12, policy, break_when_any_done=False)
    for i, stage in enumerate(env.stages()):
        out = {}
        for name, stage_learners in learners.items():
            td = batch.clone()
            stage_learners[i].estimator(td)
            out[name] = (td[stage.entry("advantage")], td[stage.entry("value_target")])
        assert torch.allclose(out["td0"][0], out["gae0"][0], atol=1e-6), stage.key
        assert torch.allclose(out["td0"][1], out["gae0"][1], atol=1e-6), stage.key
        assert not torch.allclose(out["td0"][0], out["gae"][0], atol=1e-3), stage.key


def test_standardisation_counts_only_the_weighted_transitions():
    x = torch.tensor([[1.0, 2.0, 3.0, 100.0], [5.0, -7.0, 0.5, 2.0]])
    weight = torch.tensor([[1.0, 1.0, 1.0, 0.0], [1.0, 0.0, 1.0, 1.0]])
    out = standardized(x, weight)
    counted = out[weight > 0]
    assert float(counted.mean()) == pytest.approx(0.0, abs=1e-6)
    assert float(counted.pow(2).mean()) == pytest.approx(1.0, abs=1e-6)  # population variance 1
    other = x.clone()
    other[weight == 0] = -1e6  # what an uncounted transition holds changes nothing counted
    assert torch.equal(standardized(other, weight)[weight > 0], counted)


def test_normalize_advantage_changes_the_actor_loss_not_the_logged_advantage(small_plan):
    env = make_env(SMALL, plan=small_plan)
    torch.manual_seed(0)
    plain = [StageLearner(s, a2c()) for s in env.stages()]
    torch.manual_seed(0)
    normed = [StageLearner(s, a2c(normalize_advantage=True)) for s in env.stages()]
    with torch.no_grad():
        batch = env.rollout(
            12, make_policy({lr.stage.key: lr.actor for lr in plain}), break_when_any_done=False
        )
    for a, b in zip(plain, normed, strict=True):
        la = {k: float(v.detach()) for k, v in a.losses(batch.clone()).items()}
        lb = {k: float(v.detach()) for k, v in b.losses(batch.clone()).items()}
        assert la["advantage"] == pytest.approx(lb["advantage"], abs=1e-7), a.stage.key
        assert la["critic_loss"] == pytest.approx(lb["critic_loss"], abs=1e-7), a.stage.key
        assert la["actor_loss"] != pytest.approx(lb["actor_loss"], abs=1e-6), a.stage.key


def test_bad_advantage_options_are_named():
    with pytest.raises(ConfigError, match="algorithm.advantage='td1'"):
        a2c(advantage="td1")
    with pytest.raises(ConfigError, match="algorithm.gae_lambda=1.5"):
        a2c(gae_lambda=1.5)


def test_owed_credit_pays_each_credit_to_the_slot_it_names():
    """Slot 2 pays the decision of slot 1 (lag 1) 1.0, slot 3 pays it (lag 2) 5.0, slot 3 pays slot 2 (lag 1)
    0.5; slot 1's credit at lag 2 names slot -1, before the window: nobody in it is owed that."""
    credit = torch.zeros(1, 4, 1, 2)
    credit[0, 2, 0, 0] = 1.0
    credit[0, 3, 0, 1] = 5.0
    credit[0, 3, 0, 0] = 0.5
    credit[0, 1, 0, 1] = 7.0
    assert owed_credit(credit)[0, :, 0].tolist() == [0.0, 6.0, 0.5, 0.0]


def test_store_forward_credit_reaches_the_decision_once_every_later_downlink_is_in(small_plan):
    """L = 5 lags and 6-slot windows: each window is stepped on when the next one has come (the last with
    it, at the episode end), in order, with each decision's reward plus what later slots paid it."""
    overrides = [*SMALL, *SHORT_LIVED, "env.relay_credit=store_forward", "env.batch_size=2"]
    cfg = compose(overrides)
    env = make_env(cfg=cfg, plan=build_contact_plan(plan_config(cfg)))
    assert env.credit_lags == 5
    torch.manual_seed(1)
    agent = build_agent(cfg, env)
    with torch.no_grad():
        episode = env.rollout(24, agent.policy, break_when_any_done=False)
    learner: MultiStageA2C = agent.learner
    stepped = []
    learner._step = lambda window, imitate=False, kickstart=0.0: stepped.append(window) or {}
    for i in range(4):
        learner.update(episode[:, 6 * i : 6 * (i + 1)])
        assert len(stepped) == (0, 1, 2, 4)[i]
    assert learner._pending == []
    for stage in env.stages():
        credit = episode["next", *stage.credit]  # [B, 24, n, L]: slot t pays the decision of t - lag
        owed = torch.zeros_like(episode["next", *stage.reward])
        for t in range(24):
            for lag in range(1, env.credit_lags + 1):
                if t - lag >= 0:
                    owed[:, t - lag, :, 0] += credit[:, t, :, lag - 1]
        paid = torch.cat([w["next", *stage.reward] for w in stepped], 1)
        expected = (episode["next", *stage.reward] + owed).clamp(-2, 2)
        torch.testing.assert_close(paid, expected, atol=1e-6, rtol=0, msg=stage.key)
    assert float(episode["next", "cs", "deferred_credit"].sum()) > 0  # the rollout paid some credit
    assert float(episode["next", "ncs", "deferred_credit"].sum()) > 0


def test_without_deferred_credit_every_batch_is_stepped_on_at_once(small_plan):
    env = make_env([*SMALL, "env.relay_credit=unconditional"], plan=small_plan)
    learner = MultiStageA2C(env.stages(), a2c())
    with torch.no_grad():
        batch = env.rollout(6, learner.policy, break_when_any_done=False)
    logs = learner.update(batch)
    assert {"train/cs/tms/actor_loss", "train/ncs/bms/advantage"} <= set(logs)


def test_resume_equals_uninterrupted_under_the_store_and_forward_credit(tmp_path, small_plan):
    """Checkpoints are written at episode ends, where no window waits for credit: a resumed run is the run
    (with GAE and standardised advantages too)."""
    options = [
        "env.relay_credit=store_forward",
        "algorithm.advantage=gae",
        "algorithm.normalize_advantage=true",
    ]
    base = [*SMALL, *options]
    train(compose([*base, "train.episodes=4", f"train.out_dir={tmp_path / 'a'}"]), plan=small_plan)
    train(compose([*base, "train.episodes=2", f"train.out_dir={tmp_path / 'b'}"]), plan=small_plan)
    summary = train(
        compose([*base, "train.episodes=4", "train.resume=true", f"train.out_dir={tmp_path / 'b'}"]),
        plan=small_plan,
    )
    assert summary["episodes"] == 4
    a = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert a["history"] == b["history"]
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key
