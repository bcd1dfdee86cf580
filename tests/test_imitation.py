"""Behaviour cloning before A2C (``algorithm.imitate``, beyond the paper): the actor learns the expert's
choices, the options are checked, and a training run records the expert's episodes."""

from __future__ import annotations

import json

import pytest
import torch
from conftest import SMALL
from tensordict.nn import TensorDictSequential
from torchrl.envs.utils import ExplorationType, set_exploration_type

from hicms.algorithms.a2c import A2CConfig, MultiStageA2C
from hicms.algorithms.cgr import CgrPolicy
from hicms.algorithms.imitation import ExpertLabels
from hicms.config import ConfigError, compose, shipped
from hicms.env import make_env
from hicms.env.structures import expert_entry
from hicms.experiment.train import train
from hicms.run_config import check_run

FLAT = [
    "scenario=k2",
    "time.n_slots=24",
    "algorithm=icms",
    "env.action_structure=flat",
    "algorithm.minibatch_slots=6",
]


HIERARCHICAL = [*FLAT[:2], "algorithm=hicms", "algorithm.minibatch_slots=6"]


def agreement(learner: MultiStageA2C, expert: CgrPolicy, env, seed: int) -> dict:
    """Share of the decisions with more than one feasible action where the actor's most likely action is the
    expert's, over one episode the expert drives, per action entry and over all (``"all"``; a CS's BMS
    decision counts only where its TMS keeps to the own domain: otherwise the env ignores it)."""
    torch.manual_seed(seed)
    with torch.no_grad():
        rollout = env.rollout(env.plan.n_slots, expert)
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            mine = learner.policy(rollout.exclude(*expert.out_keys).clone())
    shares, same, counted = {}, 0, 0
    for group, name in expert.out_keys:
        choice = rollout.get((group, f"{name}_mask")).sum(-1) > 1
        if (group, name) == ("cs", "action") and ("cs", "tms_action") in expert.out_keys:
            choice &= rollout.get(("cs", "tms_action")) == 0
        agree = int(((mine.get((group, name)) == rollout.get((group, name))) & choice).sum())
        shares[(group, name)] = agree / int(choice.sum())
        same, counted = same + agree, counted + int(choice.sum())
    shares["all"] = same / counted
    return shares


@pytest.mark.parametrize("structure", [FLAT, HIERARCHICAL], ids=["flat", "hierarchical"])
def test_behaviour_cloning_learns_the_expert_s_choices(structure):
    """After imitation steps on the expert's episodes the actor's most likely action is the expert's on most
    decisions with a choice, where the untrained actor agrees by chance; under the hierarchy the TMS learns
    the expert's domains and the BMS its links."""
    cfg = compose(structure)
    env = make_env(cfg=cfg)
    a2c = shipped(A2CConfig, "learner/a2c.yaml", key="algorithm", imitation_epochs=20)
    torch.manual_seed(0)
    learner = MultiStageA2C(env.stages(), a2c)
    expert = CgrPolicy(env)
    before = agreement(learner, expert, env, seed=99)
    for episode in range(10):
        torch.manual_seed(episode)
        batch = env.rollout(env.plan.n_slots, expert)
        logs = learner.update(batch, imitate=True)
    assert any(key.startswith("imitate/") for key in logs)
    after = agreement(learner, expert, env, seed=99)
    assert before["all"] < 0.5 < 0.8 < after["all"], (before, after)
    # every stage learns: the TMS its domains (two or three feasible), the BMS of a CS and of an NCS their links
    assert all(before[key] < 0.6 < 0.75 < after[key] for key in expert.out_keys), (before, after)


@pytest.mark.parametrize("algorithm", ["icms", "hicms"])
def test_a_run_imitates_then_trains_and_records_the_expert(tmp_path, algorithm):
    out = tmp_path / "run"
    summary = train(
        compose(
            [
                *SMALL,
                f"algorithm={algorithm}",
                "algorithm.episodes=2",
                "algorithm.imitate=cgr",
                "algorithm.imitation_episodes=4",
                f"train.out_dir={out}",
            ]
        )
    )
    assert summary["episodes"] == 2  # the expert's episodes are not the learner's
    written = json.loads((out / "train_summary.json").read_text())
    assert written["imitation"]["expert"] == "cgr"
    assert len(written["imitation"]["episodes"]) == 4
    assert all(0 < e["mcr"] <= 1 for e in written["imitation"]["episodes"])


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["algorithm.imitate=oracle", "algorithm.imitation_episodes=4"], "algorithm.imitate='oracle'"),
        (
            ["algorithm.imitate=cgr"],
            r"algorithm.imitation_episodes=0: must be > 0 with .* unless .*kickstart_coef",
        ),
        (
            ["algorithm.imitation_episodes=4"],
            r"algorithm.imitation_episodes=4: must be 0 without an expert",
        ),
        (["algorithm.imitation_epochs=0"], r"algorithm.imitation_epochs=0: must be a count > 0"),
        (
            ["algorithm.episodes=0"],
            r"algorithm.episodes=0: must be > 0 \(0, behaviour cloning alone, only with .*imitation_episodes > 0",
        ),
        (
            ["train.episodes=0"],
            r"train.episodes=0: must be > 0 \(0, behaviour cloning alone, only with .*imitation_episodes > 0",
        ),
        (["train.episodes=-2"], r"train.episodes=-2: must be a count >= 0"),
        (
            ["algorithm.imitate=cgr", "algorithm.imitation_episodes=3"],
            "imitation_episodes=3: .* multiple of 2",
        ),
    ],
)
def test_bad_imitation_options_name_the_key(overrides, message):
    with pytest.raises(ConfigError, match=message):
        check_run(compose([*SMALL, "algorithm=icms", *overrides]), "train")


def test_imitation_needs_a_learner():
    cfg = compose(
        ["scenario=k2", "algorithm=ncms", "+algorithm.imitate=cgr", "+algorithm.imitation_episodes=2"]
    )
    with pytest.raises(ConfigError, match="algorithm.imitate='cgr': algorithm=ncms learns nothing"):
        check_run(cfg, "train")


def test_cgr_under_the_hierarchy_makes_flat_cgr_s_choices():
    """Where the TMS may take any feasible IDL (``env.tms_aux_when=always``) the hierarchy's masks allow what
    the flat structure's do, so CGR written as TMS and BMS actions (every one allowed: the env checks them)
    runs the same episode as flat CGR: the same completions in every slot. Each flat choice maps to the two
    stages and back (``structures.tms_to_choice``)."""
    from hicms.env import structures

    runs = {}
    for structure in (["algorithm=cgr"], ["algorithm=hicms", "env.tms_aux_when=always"]):
        env = make_env(cfg=compose(["scenario=k2", "time.n_slots=36", "env.check_actions=true", *structure]))
        torch.manual_seed(0)
        with torch.no_grad():
            rollout = env.rollout(env.plan.n_slots, CgrPolicy(env))
        runs[env.structure] = rollout
    for key in (("next", "metrics", "completed"), ("next", "metrics", "dropped")):
        assert torch.equal(runs["flat"].get(key), runs["hierarchical"].get(key)), key
    assert int(runs["flat"]["next", "metrics", "completed"][:, -1].min()) > 0
    flat = runs["flat"].get(("cs", "action"))
    idl = (flat >= structures.OWN_DOMAIN_CHOICES) & (flat < structures.OWN_DOMAIN_CHOICES + env.n_aux)
    assert idl.any() and (runs["hierarchical"].get(("cs", "tms_action"))[idl] > 0).all()
    hold = env.n_relays + 1
    bms_mask = runs["hierarchical"].get(("cs", "action_mask"))
    tms, bms = structures.choice_to_stages(flat, bms_mask, env.n_aux, hold)
    back = structures.tms_to_choice(tms, structures.bms_to_choice(bms, env.n_relays), env.n_aux, env.n_relays)
    assert torch.equal(back, flat)


def test_a_resumed_imitating_run_equals_the_uninterrupted_one(tmp_path, small_plan):
    """The imitation phase runs once, before the first checkpoint: a run resumed after it does not repeat it
    and ends with the parameters of the run that was never interrupted."""
    expert = ["algorithm=icms", "algorithm.imitate=cgr", "algorithm.imitation_episodes=2"]
    train(compose([*SMALL, *expert, "train.episodes=4", f"train.out_dir={tmp_path / 'a'}"]), plan=small_plan)
    train(compose([*SMALL, *expert, "train.episodes=2", f"train.out_dir={tmp_path / 'b'}"]), plan=small_plan)
    rest = compose(
        [*SMALL, *expert, "train.episodes=4", "train.resume=true", f"train.out_dir={tmp_path / 'b'}"]
    )
    summary = train(rest, plan=small_plan)
    assert summary["episodes"] == 4
    a_summary = json.loads((tmp_path / "a" / "train_summary.json").read_text())
    assert summary["imitation"] == a_summary["imitation"] and len(summary["imitation"]["episodes"]) == 2
    a = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert a["history"] == b["history"]
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key


def test_behaviour_cloning_alone_evaluates_the_cloned_policy_and_resumes_into_a2c(tmp_path, small_plan):
    """``train.episodes=0`` with an expert: the run clones the expert, checkpoints and evaluates the cloned
    policy; resumed with more episodes it trains them with A2C and ends where a run that never stopped does."""
    expert = ["algorithm=icms", "algorithm.imitate=cgr", "algorithm.imitation_episodes=2"]
    alone = train(
        compose([*SMALL, *expert, "train.episodes=0", f"train.out_dir={tmp_path / 'b'}"]), plan=small_plan
    )
    assert alone["episodes"] == 0 and alone["updates"] == 0 and alone["history"] == []
    assert len(alone["imitation"]["episodes"]) == 2
    saved = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert saved["progress"]["rounds"] == 0 and saved["history"] == []
    assert 0 < alone["eval"]["mean"]["mcr"] <= 1  # the cloned policy's evaluation
    train(compose([*SMALL, *expert, "train.episodes=4", f"train.out_dir={tmp_path / 'a'}"]), plan=small_plan)
    more = [*SMALL, *expert, "train.episodes=4", "train.resume=true", f"train.out_dir={tmp_path / 'b'}"]
    assert train(compose(more), plan=small_plan)["episodes"] == 4
    a = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert a["history"] == b["history"]
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key


@pytest.mark.parametrize("structure", [FLAT, HIERARCHICAL], ids=["flat", "hierarchical"])
def test_expert_labels_are_the_expert_s_choices_on_the_learner_s_states(structure):
    """Appended to the learner's policy, ``ExpertLabels`` writes beside each action what the expert chooses
    in that state (the learner's own actions untouched), and a CS's BMS label counts only where the
    expert's TMS keeps to the own domain."""
    env = make_env(cfg=compose(structure))
    torch.manual_seed(0)
    learner = MultiStageA2C(env.stages(), shipped(A2CConfig, "learner/a2c.yaml", key="algorithm"))
    expert = CgrPolicy(env)
    rollout = env.rollout(env.plan.n_slots, TensorDictSequential(learner.policy, ExpertLabels(expert)))
    differs = 0
    for t in range(env.plan.n_slots):
        step = rollout[..., t]
        chosen = expert(step.select(*expert.in_keys).clone())
        for key in expert.out_keys:
            assert torch.equal(step.get(expert_entry(key)), chosen.get(key)), (t, key)
            differs += int((step.get(key) != chosen.get(key)).sum())
        counts = step.get(expert_entry(("cs", "action"), "counts"))
        if ("cs", "tms_action") in expert.out_keys:
            assert torch.equal(counts, chosen.get(("cs", "tms_action")) == 0)
        else:
            assert bool(counts.all())
    assert differs > 0  # the untrained learner acts on its own


@pytest.mark.parametrize("structure", [FLAT, HIERARCHICAL], ids=["flat", "hierarchical"])
def test_kickstarting_pulls_the_learner_to_the_expert_s_choices(structure):
    """A2C steps whose loss holds the expert's cross-entropy on the learner's own states bring the actor's
    most likely actions to the expert's; the same steps without it do not."""
    env = make_env(cfg=compose(structure))
    expert = CgrPolicy(env)
    after = {}
    for weight in (0.0, 5.0):
        torch.manual_seed(0)
        learner = MultiStageA2C(env.stages(), shipped(A2CConfig, "learner/a2c.yaml", key="algorithm"))
        behaviour = TensorDictSequential(learner.policy, ExpertLabels(expert))
        for episode in range(20):
            torch.manual_seed(episode)
            logs = learner.update(env.rollout(env.plan.n_slots, behaviour), kickstart=weight)
        assert any(key.endswith("/kickstart_loss") for key in logs) == (weight > 0)
        after[weight] = agreement(learner, expert, env, seed=99)
    assert after[0.0]["all"] < 0.6 < 0.7 < after[5.0]["all"], after


def test_the_kickstart_weight_decays_linearly_to_zero():
    a2c = shipped(A2CConfig, "learner/a2c.yaml", key="algorithm", imitate="cgr", kickstart_coef=2.0)
    assert [a2c.kickstart_weight(e) for e in (0, 10, 500)] == [2.0, 2.0, 2.0]
    a2c = shipped(
        A2CConfig,
        "learner/a2c.yaml",
        key="algorithm",
        imitate="cgr",
        kickstart_coef=2.0,
        kickstart_decay_episodes=4,
    )
    assert [a2c.kickstart_weight(e) for e in range(6)] == [2.0, 1.5, 1.0, 0.5, 0.0, 0.0]


def test_a_resumed_kickstarted_run_equals_the_uninterrupted_one(tmp_path, small_plan):
    """Kickstarting without behaviour cloning before it: the labels and the weight's schedule (by A2C
    episode) survive a resume."""
    kick = [
        "algorithm=hicms",
        "algorithm.imitate=cgr",
        "algorithm.kickstart_coef=1.0",
        "algorithm.kickstart_decay_episodes=4",
    ]
    train(compose([*SMALL, *kick, "train.episodes=4", f"train.out_dir={tmp_path / 'a'}"]), plan=small_plan)
    train(compose([*SMALL, *kick, "train.episodes=2", f"train.out_dir={tmp_path / 'b'}"]), plan=small_plan)
    rest = [*SMALL, *kick, "train.episodes=4", "train.resume=true", f"train.out_dir={tmp_path / 'b'}"]
    train(compose(rest), plan=small_plan)
    a = torch.load(tmp_path / "a" / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "b" / "checkpoint.pt", weights_only=True)
    assert a["history"] == b["history"]
    for key in a["model"]:
        assert torch.equal(a["model"][key], b["model"][key]), key
    # the weight of each window by the A2C episodes before it: 1 for the first round's, 1 - 2 / 4 the second's
    (logged,) = (tmp_path / "a" / "logs").rglob("kickstart_weight.csv")
    assert sorted({float(line.split(",")[-1]) for line in logged.read_text().split()}) == [0.5, 1.0]
