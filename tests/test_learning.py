"""Issue 4: configs, models, the A2C update, training, resume, logging and bad input."""

from __future__ import annotations

import copy
import json

import pytest
import torch
from conftest import SMALL
from omegaconf import OmegaConf
from tensordict import TensorDict

from hicms.algorithms import ALGORITHMS, build_agent
from hicms.algorithms.a2c import A2CConfig, StageLearner
from hicms.checkpoint import CheckpointError
from hicms.config import ConfigError, compose, plan_config, shipped
from hicms.env import make_env
from hicms.experiment.evaluate import evaluate
from hicms.experiment.train import train
from hicms.models import FourBranchNet, make_actor
from hicms.network.contact_plan import build_contact_plan


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("logger", ["csv", "wandb", "tensorboard"])
def test_every_algorithm_and_logger_config_composes(algorithm, logger):
    cfg = compose([f"algorithm={algorithm}", f"logger={logger}"])
    assert cfg.algorithm.name == algorithm
    assert cfg.env.action_structure == cfg.algorithm.action_structure
    assert cfg.logger.backend == logger


def test_four_branch_net_keeps_agents_apart():
    torch.manual_seed(0)
    net = FourBranchNet(
        n_agents=3, n_entities=5, n_out=6, branch_width=8, hidden_width=16, share_params=False, head_gain=1.0
    )
    x = torch.rand(7, 3, 4, 5)
    y = net(x)
    assert y.shape == (7, 3, 6)
    x2 = x.clone()
    x2[:, 0] += 1.0
    y2 = net(x2)
    assert torch.equal(y[:, 1:], y2[:, 1:])  # agent 1 and 2 never see agent 0's input
    assert not torch.equal(y[:, 0], y2[:, 0])
    shared = FourBranchNet(3, 5, 6, 8, 16, share_params=True, head_gain=1.0)
    same = x[:, :1].expand(-1, 3, -1, -1)
    out = shared(same)
    assert torch.allclose(out[:, 0], out[:, 2])  # one parameter set for the group


def per_agent_reference(net: FourBranchNet, x: torch.Tensor, agent: int) -> torch.Tensor:
    """One agent's output, layer by layer with ``torch.nn.functional.linear`` (the paper's network)."""
    linear = torch.nn.functional.linear
    copy = 0 if net.branches.weight.shape[0] == 1 else agent
    w, bias = net.branches.weight[copy], net.branches.bias[copy, :, 0]  # [4, E, b], [4, b]
    branches = [torch.relu(linear(x[..., agent, f, :], w[f].T, bias[f])) for f in range(4)]
    hidden = torch.relu(linear(torch.cat(branches, -1), net.joint.weight[copy].T, net.joint.bias[copy, 0]))
    return linear(hidden, net.head.weight[copy].T, net.head.bias[copy, 0])


@pytest.mark.parametrize("share_params", [False, True])
@pytest.mark.parametrize("batch", [(), (1,), (7,), (2, 3)])
def test_four_branch_net_is_the_per_agent_network(share_params, batch):
    torch.manual_seed(0)
    net = FourBranchNet(3, 5, 6, 8, 16, share_params=share_params, head_gain=1.0)
    for p in net.parameters():  # biases start at zero: give them values
        p.data.uniform_(-1.0, 1.0)
    x = torch.rand(*batch, 3, 4, 5)
    y = net(x)
    assert y.shape == (*batch, 3, 6)
    for agent in range(3):
        assert torch.allclose(y[..., agent, :], per_agent_reference(net, x, agent), atol=1e-5)


def test_orthogonal_init_per_agent():
    net = FourBranchNet(2, 5, 6, 8, 16, share_params=False, head_gain=1.0)
    w = net.joint.weight[1]  # [32, 16]: orthonormal columns (gain sqrt 2)
    assert torch.allclose(w.T @ w, 2.0 * torch.eye(16), atol=1e-4)


def test_masked_action_gets_probability_zero(small_plan):
    env = make_env(SMALL, plan=small_plan)
    stage = env.stages()[-1]
    actor = make_actor(stage, 8, 16, share_params=False)
    td = env.reset()
    dist = actor.get_dist(td)
    probs = dist.probs
    mask = td[stage.mask]
    assert probs.shape == mask.shape
    assert torch.all(probs[~mask] == 0)
    assert torch.allclose(probs.sum(-1), torch.ones(probs.shape[:-1]))
    for _ in range(5):
        action = actor(td.clone())[stage.action]
        assert mask.gather(-1, action[..., None]).all()


def _fixed_batch(env, policy, steps: int) -> TensorDict:
    with torch.no_grad():
        return env.rollout(steps, policy, break_when_any_done=False)


def test_a2c_update_changes_parameters_and_lowers_critic_loss(small_plan):
    torch.manual_seed(0)
    env = make_env(SMALL, plan=small_plan)
    # a target critic that (almost) stands still keeps the regression targets fixed across the update
    cfg = shipped(A2CConfig, "learner/a2c.yaml", target_tau=1e-9)
    learners = [StageLearner(s, cfg) for s in env.stages()]
    from hicms.models import make_policy

    policy = make_policy({lr.stage.key: lr.actor for lr in learners})
    batch = _fixed_batch(env, policy, 6)
    for learner in learners:
        before = [p.detach().clone() for p in [*learner.actor.parameters(), *learner.critic.parameters()]]
        first = learner.losses(batch.clone())["critic_loss"].item()
        learner.update(batch.clone())
        after = [*learner.actor.parameters(), *learner.critic.parameters()]
        assert all(not torch.equal(a, b) for a, b in zip(after, before, strict=True)), learner.stage.key
        last = learner.losses(batch.clone())["critic_loss"].item()
        assert last < first, (learner.stage.key, first, last)


def test_training_writes_checkpoint_logs_and_evaluation(tmp_path, small_plan):
    cfg = compose([*SMALL, "train.episodes=4", f"train.out_dir={tmp_path}"])
    summary = train(cfg, plan=small_plan)
    assert summary["episodes"] == 4
    assert (tmp_path / "checkpoint.pt").exists()
    assert (tmp_path / "eval.json").exists()
    scalars = list((tmp_path / "logs").rglob("*.csv"))
    names = {p.stem for p in scalars}
    assert {"mcr", "actor_loss", "critic_loss"} <= names
    result = json.loads((tmp_path / "eval.json").read_text())
    assert result["algorithm"] == "hicms" and len(result["episodes"]) == 2
    for ep in result["episodes"]:
        assert ep["generated"] == ep["completed"] + ep["expired"] + ep["dropped"] + ep["stored_end"]


def test_resume_equals_uninterrupted(tmp_path, small_plan):
    straight = compose([*SMALL, "train.episodes=4", f"train.out_dir={tmp_path / 'a'}"])
    train(straight, plan=small_plan)
    first = compose([*SMALL, "train.episodes=2", f"train.out_dir={tmp_path / 'b'}"])
    train(first, plan=small_plan)
    rest = compose([*SMALL, "train.episodes=4", "train.resume=true", f"train.out_dir={tmp_path / 'b'}"])
    summary = train(rest, plan=small_plan)
    assert summary["episodes"] == 4
    a = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert a["history"] == b["history"]
    assert a["model"].keys() == b["model"].keys()
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key


def test_hicms_beats_bts_after_a_few_dozen_episodes(tmp_path):
    overrides = [
        "scenario=k2",
        "time.n_slots=72",
        "train.envs=4",
        "train.progress=false",
        "eval.episodes=4",
        "train.episodes=32",
        "train.checkpoint_every=100",
        "seed=0",
    ]
    plan = build_contact_plan(plan_config(compose(overrides)))
    trained = train(compose([*overrides, f"train.out_dir={tmp_path}"]), plan=plan)["eval"]
    random = evaluate(compose([*overrides, "algorithm=bts"]), plan=plan)
    gap = trained["mean"]["completed"] - random["mean"]["completed"]
    assert gap > 2 * (random["ci95"]["completed"] or 0), (trained["mean"], random["mean"])


def test_wandb_offline_run_writes_its_folder(tmp_path, small_plan, monkeypatch):
    monkeypatch.setenv("WANDB_MODE", "offline")
    monkeypatch.setenv("WANDB_SILENT", "true")
    cfg = compose([*SMALL, "train.episodes=2", "logger=wandb", f"train.out_dir={tmp_path}"])
    train(cfg, plan=small_plan)
    runs = list((tmp_path / "wandb").glob("offline-run-*"))
    assert runs, list(tmp_path.rglob("*"))[:20]
    assert any(p.suffix == ".wandb" for p in runs[0].iterdir())


def test_unknown_algorithm_and_scenario_are_named():
    with pytest.raises(Exception, match="algorithm"):
        compose(["algorithm=nope"])
    with pytest.raises(Exception, match="scenario"):
        compose(["scenario=k99"])
    cfg = compose([])
    cfg = copy.deepcopy(cfg)
    cfg.algorithm.name = "nope"
    with pytest.raises(ConfigError, match="algorithm.name='nope'"):
        build_agent(cfg, make_env(SMALL))


def test_negative_learning_rate_is_named(small_plan):
    cfg = compose([*SMALL, "algorithm.actor_lr=-0.1"])
    with pytest.raises(ConfigError, match=r"algorithm.actor_lr=-0.1"):
        build_agent(cfg, make_env(SMALL, plan=small_plan))


def test_checkpoint_from_another_scenario_or_corrupted_is_refused(tmp_path, small_plan):
    cfg = compose([*SMALL, "train.episodes=2", f"train.out_dir={tmp_path}"])
    train(cfg, plan=small_plan)
    ckpt = tmp_path / "checkpoint.pt"
    other = compose(["scenario=k3", "time.n_slots=24", "eval.episodes=1", f"checkpoint={ckpt}"])
    with pytest.raises(CheckpointError, match="scenario"):
        evaluate(other)
    bad = tmp_path / "bad.pt"
    bad.write_bytes(ckpt.read_bytes()[:100])
    with pytest.raises(CheckpointError, match="corrupted"):
        evaluate(compose([*SMALL, f"checkpoint={bad}"]), plan=small_plan)
    with pytest.raises(CheckpointError, match="no such file"):
        evaluate(compose([*SMALL, f"checkpoint={tmp_path / 'missing.pt'}"]), plan=small_plan)


def test_learned_evaluation_needs_a_checkpoint(small_plan):
    with pytest.raises(ConfigError, match="checkpoint=PATH"):
        evaluate(compose(SMALL), plan=small_plan)


def test_the_a2c_settings_are_written_once_in_the_shipped_learner_file():
    """A2CConfig declares no values (conf/learner/a2c.yaml is their one place), and every learned algorithm
    takes that block whole."""
    import dataclasses

    from hicms.algorithms.a2c import A2CConfig

    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(A2CConfig))
    with pytest.raises(TypeError):
        A2CConfig()
    settings = dataclasses.asdict(shipped(A2CConfig, "learner/a2c.yaml", key="algorithm"))
    assert settings["gamma"] == 0.99 and settings["minibatch_slots"] == 72  # the paper's values
    for algorithm in ("hicms", "idms", "icms"):
        composed = OmegaConf.to_container(compose([f"algorithm={algorithm}"]).algorithm)
        assert {k: composed[k] for k in settings} == settings
