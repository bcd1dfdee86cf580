"""Multi-agent A2C with TD-error advantages and target critics (paper, "Setting and Updating of the Actor and
Critic Networks"), one actor, critic and target critic per decision stage (CS TMS, CS BMS, NCS BMS).

For every stage, with V^- the target critic:
    R^ = r + gamma V^-(s')          (TorchRL's TD0Estimator on the target critic: the value target)
    W  = R^ - V^-(s)                (the TD error used as the advantage)
    L_actor  = -mean_t log pi(a|s) W
    L_critic = 1/2 mean_t (R^ - V(s))^2
Each agent's loss is a mean over its own transitions; agents' losses are summed, so each agent's gradient has
the scale of a single-agent A2C. A CS's BMS transitions count only where the BMS action took effect (its TMS
stage chose its own domain).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictSequential
from torchrl.objectives.value import TD0Estimator

from hicms.config import ConfigError, require
from hicms.models import Stage, make_actor, make_critic, make_policy


@dataclass
class A2CConfig:
    gamma: float = 0.99
    actor_lr: float = 2.5e-4
    critic_lr: float = 1.0e-4
    minibatch_slots: int = 72
    episodes: int = 500
    rmsprop_alpha: float = 0.99
    rmsprop_eps: float = 1e-5
    target_tau: float = 0.05
    entropy_coef: float = 0.0
    max_grad_norm: float = 10.0
    branch_width: int = 32
    hidden_width: int = 64
    share_params: bool = False

    def validate(self, path: str) -> None:
        require(0.0 <= self.gamma < 1.0, f"{path}.gamma", self.gamma, "must lie in [0, 1)")
        require(self.actor_lr > 0, f"{path}.actor_lr", self.actor_lr, "a learning rate must be > 0")
        require(self.critic_lr > 0, f"{path}.critic_lr", self.critic_lr, "a learning rate must be > 0")
        require(self.minibatch_slots > 0, f"{path}.minibatch_slots", self.minibatch_slots, "must be > 0")
        require(self.episodes > 0, f"{path}.episodes", self.episodes, "must be > 0")
        require(
            0.0 <= self.rmsprop_alpha < 1.0, f"{path}.rmsprop_alpha", self.rmsprop_alpha, "must lie in [0, 1)"
        )
        require(self.rmsprop_eps > 0, f"{path}.rmsprop_eps", self.rmsprop_eps, "must be > 0")
        require(self.entropy_coef >= 0, f"{path}.entropy_coef", self.entropy_coef, "must be >= 0")
        require(self.max_grad_norm > 0, f"{path}.max_grad_norm", self.max_grad_norm, "must be > 0")
        require(0.0 < self.target_tau <= 1.0, f"{path}.target_tau", self.target_tau, "must lie in (0, 1]")
        require(self.branch_width > 0, f"{path}.branch_width", self.branch_width, "a layer width must be > 0")
        require(self.hidden_width > 0, f"{path}.hidden_width", self.hidden_width, "a layer width must be > 0")


class StageLearner(torch.nn.Module):
    """Actor, critic, target critic, TD(0) estimator and optimisers of one stage."""

    def __init__(self, stage: Stage, cfg: A2CConfig):
        super().__init__()
        self.stage = stage
        self.actor = make_actor(stage, cfg.branch_width, cfg.hidden_width, cfg.share_params)
        self.critic = make_critic(stage, cfg.branch_width, cfg.hidden_width, cfg.share_params)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        g = stage.group
        self.estimator = TD0Estimator(gamma=cfg.gamma, value_network=self.target_critic)
        self.estimator.set_keys(
            value=stage.entry("state_value"),
            reward=stage.reward,
            done=(g, "done"),
            terminated=(g, "terminated"),
            advantage=stage.entry("advantage"),
            value_target=stage.entry("value_target"),
        )
        rms = dict(alpha=cfg.rmsprop_alpha, eps=cfg.rmsprop_eps)
        self.actor_opt = torch.optim.RMSprop(self.actor.parameters(), lr=cfg.actor_lr, **rms)
        self.critic_opt = torch.optim.RMSprop(self.critic.parameters(), lr=cfg.critic_lr, **rms)
        self.cfg = cfg

    def losses(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        stage = self.stage
        with torch.no_grad():
            self.estimator(batch)
        advantage = batch.get(stage.entry("advantage"))[..., 0]
        target = batch.get(stage.entry("value_target"))[..., 0]
        if stage.active is not None:
            weight = batch.get(("next", *stage.active))[..., 0].float()
        else:
            weight = torch.ones_like(advantage)
        count = weight.flatten(0, -2).sum(0).clamp_min(1.0)  # transitions per agent
        dist = self.actor.get_dist(batch)
        log_prob = dist.log_prob(batch.get(stage.action))
        actor_loss = (-(log_prob * advantage * weight).flatten(0, -2).sum(0) / count).sum()
        entropy = (dist.entropy() * weight).flatten(0, -2).sum(0) / count
        value = self.critic(batch).get(stage.entry("state_value"))[..., 0]
        critic_loss = (0.5 * ((target - value) ** 2 * weight).flatten(0, -2).sum(0) / count).sum()
        return {
            "actor_loss": actor_loss,
            "critic_loss": critic_loss,
            "entropy": entropy.mean(),
            "advantage": (advantage * weight).sum() / weight.sum().clamp_min(1.0),
        }

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        out = self.losses(batch)
        loss = out["actor_loss"] - self.cfg.entropy_coef * out["entropy"] * self.stage.n_agents
        self.actor_opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.actor.parameters(), self.cfg.max_grad_norm)
        self.actor_opt.step()
        self.critic_opt.zero_grad(set_to_none=True)
        out["critic_loss"].backward()
        torch.nn.utils.clip_grad_norm_(self.critic.parameters(), self.cfg.max_grad_norm)
        self.critic_opt.step()
        with torch.no_grad():
            tau = self.cfg.target_tau
            for p, tp in zip(self.critic.parameters(), self.target_critic.parameters(), strict=True):
                tp.lerp_(p, tau)
        return {k: float(v.detach()) for k, v in out.items()}


class HierarchicalA2C(torch.nn.Module):
    """All stages of one algorithm (HICMS, IDMS or ICMS: the env's action structure decides the stages)."""

    def __init__(self, stages: list[Stage], cfg: A2CConfig):
        super().__init__()
        if not stages:
            raise ConfigError("algorithm: the environment exposes no decision stage to learn")
        self.learners = torch.nn.ModuleDict({s.key: StageLearner(s, cfg) for s in stages})
        self.policy: TensorDictSequential = make_policy({k: lr.actor for k, lr in self.learners.items()})

    def update(self, batch: TensorDictBase) -> dict[str, float]:
        """One A2C step per stage on a [B, T] batch of transitions; returns train/{group}/{stage}/... scalars."""
        logs = {}
        for learner in self.learners.values():
            for name, value in learner.update(batch).items():
                logs[f"train/{learner.stage.group}/{learner.stage.name}/{name}"] = value
        return logs

    def optimizer_state(self) -> dict:
        return {
            k: {"actor": lr.actor_opt.state_dict(), "critic": lr.critic_opt.state_dict()}
            for k, lr in self.learners.items()
        }

    def load_optimizer_state(self, state: dict) -> None:
        for k, lr in self.learners.items():
            lr.actor_opt.load_state_dict(state[k]["actor"])
            lr.critic_opt.load_state_dict(state[k]["critic"])
