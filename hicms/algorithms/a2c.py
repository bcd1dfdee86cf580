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

Beyond the paper (``A2CConfig``): ``advantage=gae`` takes TorchRL's ``GAE`` on the same target critic (W the
lambda-weighted sum of TD errors, R^ = W + V^-(s); ``target_tau=1`` makes V^- the critic itself), and
``normalize_advantage`` standardises W over each stage's counted transitions of the update. Under
``env.relay_credit=store_forward`` the credit of a downlink reaches the relay decision that earned it
(``MultiStageA2C.update``).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.objectives.value import GAE, TD0Estimator, ValueEstimatorBase

from hicms.config import ConfigError, require
from hicms.env.cms_env import REWARD_CLIP
from hicms.env.structures import Stage
from hicms.errors import HicmsError
from hicms.models import make_actor, make_critic, make_policy

ADVANTAGES = ("td0", "gae")
EXPERTS = ("none", "cgr", "cgr_station")


@dataclass
class A2CConfig:
    """The A2C hyperparameters every learned algorithm trains with: their values, and what each means, are in
    conf/learner/a2c.yaml alone (``hicms.config.shipped(A2CConfig, "learner/a2c.yaml")`` builds them)."""

    gamma: float
    actor_lr: float
    critic_lr: float
    minibatch_slots: int
    episodes: int
    rmsprop_alpha: float
    rmsprop_eps: float
    target_tau: float
    entropy_coef: float
    max_grad_norm: float
    branch_width: int
    hidden_width: int
    share_params: bool
    advantage: str
    gae_lambda: float
    normalize_advantage: bool
    imitate: str
    imitation_episodes: int
    imitation_epochs: int
    kickstart_coef: float
    kickstart_decay_episodes: int

    def validate(self, path: str) -> None:
        require(0.0 <= self.gamma < 1.0, f"{path}.gamma", self.gamma, "must lie in [0, 1)")
        for name in ("actor_lr", "critic_lr"):
            value = getattr(self, name)
            require(0 < value <= 1, f"{path}.{name}", value, "a learning rate must lie in (0, 1]")
        require(self.minibatch_slots > 0, f"{path}.minibatch_slots", self.minibatch_slots, "must be > 0")
        require(
            self.episodes > 0 or (self.episodes == 0 and self.imitation_episodes > 0),
            f"{path}.episodes",
            self.episodes,
            f"must be > 0 (0, behaviour cloning alone, only with {path}.imitation_episodes > 0)",
        )
        require(
            0.0 <= self.rmsprop_alpha < 1.0, f"{path}.rmsprop_alpha", self.rmsprop_alpha, "must lie in [0, 1)"
        )
        require(self.rmsprop_eps > 0, f"{path}.rmsprop_eps", self.rmsprop_eps, "must be > 0")
        require(self.entropy_coef >= 0, f"{path}.entropy_coef", self.entropy_coef, "must be >= 0")
        require(self.max_grad_norm > 0, f"{path}.max_grad_norm", self.max_grad_norm, "must be > 0")
        require(0.0 < self.target_tau <= 1.0, f"{path}.target_tau", self.target_tau, "must lie in (0, 1]")
        for name in ("branch_width", "hidden_width"):
            value = getattr(self, name)
            require(0 < value <= 4096, f"{path}.{name}", value, "a layer width must lie in [1, 4096]")
        require(self.advantage in ADVANTAGES, f"{path}.advantage", self.advantage, f"one of {ADVANTAGES}")
        require(0.0 <= self.gae_lambda <= 1.0, f"{path}.gae_lambda", self.gae_lambda, "must lie in [0, 1]")
        require(self.imitate in EXPERTS, f"{path}.imitate", self.imitate, f"must be one of {EXPERTS}")
        require(
            self.imitation_episodes >= 0,
            f"{path}.imitation_episodes",
            self.imitation_episodes,
            "must be a count >= 0",
        )
        require(
            self.imitation_epochs > 0,
            f"{path}.imitation_epochs",
            self.imitation_epochs,
            "must be a count > 0",
        )
        require(
            self.imitate != "none" or self.imitation_episodes == 0,
            f"{path}.imitation_episodes",
            self.imitation_episodes,
            f"must be 0 without an expert ({path}.imitate={self.imitate!r})",
        )
        require(self.kickstart_coef >= 0, f"{path}.kickstart_coef", self.kickstart_coef, "must be >= 0")
        require(
            self.kickstart_decay_episodes >= 0,
            f"{path}.kickstart_decay_episodes",
            self.kickstart_decay_episodes,
            "must be a count >= 0",
        )
        require(
            self.imitate == "none" or self.imitation_episodes > 0 or self.kickstart_coef > 0,
            f"{path}.imitation_episodes",
            self.imitation_episodes,
            f"must be > 0 with {path}.imitate={self.imitate!r}, unless {path}.kickstart_coef > 0",
        )
        require(
            self.imitate != "none" or self.kickstart_coef == 0,
            f"{path}.kickstart_coef",
            self.kickstart_coef,
            f"must be 0 without an expert to kickstart from ({path}.imitate)",
        )

    def kickstart_weight(self, episode: int) -> float:
        """The expert's cross-entropy weight for A2C episode ``episode`` (0-based)."""
        if self.kickstart_decay_episodes == 0:
            return self.kickstart_coef
        return self.kickstart_coef * max(0.0, 1.0 - episode / self.kickstart_decay_episodes)


def advantage_estimator(stage: Stage, cfg: A2CConfig, value_network: TensorDictModule) -> ValueEstimatorBase:
    """TorchRL's TD(0) estimator or GAE (``cfg.advantage``) on ``value_network``, reading the stage's reward
    and its group's done flags and writing its advantage and value target. The entries keep their trailing
    agent dims ([B, T, n, 1]): TorchRL's estimators run along the time dim of the [B, T] batch."""
    if cfg.advantage == "gae":
        estimator = GAE(gamma=cfg.gamma, lmbda=cfg.gae_lambda, value_network=value_network)
    else:
        estimator = TD0Estimator(gamma=cfg.gamma, value_network=value_network)
    estimator.set_keys(
        value=stage.entry("state_value"),
        reward=stage.reward,
        done=(stage.group, "done"),
        terminated=(stage.group, "terminated"),
        advantage=stage.entry("advantage"),
        value_target=stage.entry("value_target"),
    )
    return estimator


def standardized(x: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """``x`` less its ``weight``-weighted mean, over its weighted standard deviation: the counted transitions
    alone set the scale (TorchRL's ``GAE(average_gae=True)`` would count a CS's inactive BMS transitions too,
    and TD(0) has no such option)."""
    total = weight.sum().clamp_min(1.0)
    mean = (x * weight).sum() / total
    std = (((x - mean) ** 2 * weight).sum() / total).sqrt()
    return (x - mean) / std.clamp_min(1e-8)


class TrainingDiverged(HicmsError):
    """An update that left non-finite losses or parameters: the settings, not the code, are at fault."""


class StageLearner(torch.nn.Module):
    """Actor, critic, target critic, advantage estimator (TD(0) or GAE) and optimisers of one stage."""

    def __init__(self, stage: Stage, cfg: A2CConfig):
        super().__init__()
        self.stage = stage
        self.actor = make_actor(stage, cfg.branch_width, cfg.hidden_width, cfg.share_params)
        self.critic = make_critic(stage, cfg.branch_width, cfg.hidden_width, cfg.share_params)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.estimator = advantage_estimator(stage, cfg, self.target_critic)
        rms = dict(alpha=cfg.rmsprop_alpha, eps=cfg.rmsprop_eps)
        self.actor_opt = torch.optim.RMSprop(self.actor.parameters(), lr=cfg.actor_lr, **rms)
        self.critic_opt = torch.optim.RMSprop(self.critic.parameters(), lr=cfg.critic_lr, **rms)
        self.cfg = cfg

    def losses(self, batch: TensorDictBase, kickstart: bool = False) -> dict[str, torch.Tensor]:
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
        mean_advantage = (advantage * weight).sum() / weight.sum().clamp_min(1.0)
        if self.cfg.normalize_advantage:
            advantage = standardized(advantage, weight)
        dist = self.actor.get_dist(batch)
        log_prob = dist.log_prob(batch.get(stage.action))
        actor_loss = (-(log_prob * advantage * weight).flatten(0, -2).sum(0) / count).sum()
        # behaviour cloning: the cross-entropy of the batch's actions (an expert's) under the actor
        imitation_loss = (-(log_prob * weight).flatten(0, -2).sum(0) / count).sum()
        entropy = (dist.entropy() * weight).flatten(0, -2).sum(0) / count
        extra = {}
        if kickstart:  # the cross-entropy of the expert's choices on the learner's own states
            counts = batch.get(stage.expert_counts).float()  # [B, T, n], as the actions
            expert_log_prob = dist.log_prob(batch.get(stage.expert_action))
            labelled = counts.flatten(0, -2).sum(0).clamp_min(1.0)
            extra["kickstart_loss"] = (-(expert_log_prob * counts).flatten(0, -2).sum(0) / labelled).sum()
        value = self.critic(batch).get(stage.entry("state_value"))[..., 0]
        critic_loss = (0.5 * ((target - value) ** 2 * weight).flatten(0, -2).sum(0) / count).sum()
        return {
            "actor_loss": actor_loss,
            "imitation_loss": imitation_loss,
            "critic_loss": critic_loss,
            "entropy": entropy.mean(),
            "advantage": mean_advantage,  # before any standardisation
            **extra,
        }

    def update(
        self, batch: TensorDictBase, imitate: bool = False, kickstart: float = 0.0
    ) -> dict[str, float]:
        """One step of the actor (A2C's policy gradient, plus ``kickstart`` times the cross-entropy of the
        expert's labels; or with ``imitate`` the cross-entropy of the batch's actions) and of the critic
        (towards the value target of the policy that acted, in every case)."""
        out = self.losses(batch, kickstart=kickstart > 0)
        if imitate:
            loss = out["imitation_loss"]
        else:
            loss = out["actor_loss"] - self.cfg.entropy_coef * out["entropy"] * self.stage.n_agents
            if kickstart > 0:
                loss = loss + kickstart * out["kickstart_loss"]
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
        logs = {k: float(v.detach()) for k, v in out.items()}
        self._check_finite(logs)
        return logs

    def _check_finite(self, logs: dict[str, float]) -> None:
        """A diverged update is named here, not later as a sampling error on NaN probabilities."""
        params = [*self.actor.parameters(), *self.critic.parameters()]
        if all(math.isfinite(v) for v in logs.values()) and all(bool(p.isfinite().all()) for p in params):
            return
        raise TrainingDiverged(
            f"training diverged: stage {self.stage.key}'s losses or parameters are not finite after an update "
            f"(actor_loss={logs['actor_loss']:.3g}, critic_loss={logs['critic_loss']:.3g}); lower "
            f"algorithm.actor_lr={self.cfg.actor_lr:g} or algorithm.critic_lr={self.cfg.critic_lr:g}"
        )


def owed_credit(credit: torch.Tensor) -> torch.Tensor:
    """What each slot's decision is owed: ``credit`` [B, T, n, L] holds what slot t paid the decision of slot
    t - l (l = 1..L); the result [B, T, n] sums, for the decision of slot t, what slots t + 1 .. t + L paid it
    (those within the T slots). A loop over the L lags, each one shifted add over all slots and agents."""
    owed = torch.zeros_like(credit[..., 0])
    slots = credit.shape[1]
    for lag in range(1, min(credit.shape[-1], slots - 1) + 1):
        owed[:, : slots - lag] += credit[:, lag:, :, lag - 1]
    return owed


class MultiStageA2C(torch.nn.Module):
    """All stages of one algorithm (HICMS, IDMS or ICMS: the env's action structure decides the stages)."""

    def __init__(self, stages: list[Stage], cfg: A2CConfig):
        super().__init__()
        if not stages:
            raise ConfigError("algorithm: the environment exposes no decision stage to learn")
        self.learners = torch.nn.ModuleDict({s.key: StageLearner(s, cfg) for s in stages})
        self.policy: TensorDictSequential = make_policy({k: lr.actor for k, lr in self.learners.items()})
        # collected windows whose decisions may still be paid a deferred relay credit
        self._pending: list[TensorDictBase] = []

    def update(
        self, batch: TensorDictBase, imitate: bool = False, kickstart: float = 0.0
    ) -> dict[str, float]:
        """One A2C step per stage on each [B, T] window of transitions whose rewards are settled; returns the
        train/{group}/{stage}/... scalars of the last window stepped on (an empty dict if none was).

        Without a deferred credit (every ``env.relay_credit`` but ``store_forward``) the batch is that window.
        With one, a window waits until the windows collected after it span the credit's L lags (so every
        downlink that could pay one of its decisions has happened) or its episode has ended (every window
        then goes); its decisions are then paid the credits that its own and the later slots reported
        (``owed_credit``), and it is stepped on. There is still one step per window and the windows go in
        order, each up to ceil(L / T) windows later than it was collected: at L = 71 lags (the 72-slot OM
        survival) and T = 72 slots, one window late, under a policy one step newer than the one that acted.
        A window closing an episode is never left waiting, so a checkpoint (written at episode ends) holds no
        pending window.

        With ``imitate`` the batch's actions are an expert's (``algorithm.imitate``): each actor takes
        ``algorithm.imitation_epochs`` steps towards them on each window (behaviour cloning, supervised, so a
        window may serve many steps) and each critic as many towards the expert's values, so A2C starts from
        the expert's policy with a critic that knows it. With ``kickstart`` > 0 the batch also carries the
        expert's labels (``ExpertLabels``) and each actor's A2C loss adds their cross-entropy so weighted.
        """
        if all(lr.stage.credit is None for lr in self.learners.values()):
            return self._step(batch, imitate, kickstart)
        self._pending.append(batch)
        ended = bool(batch.get(("next", "done"))[:, -1].all())
        lags = next(
            batch.get(("next", *lr.stage.credit)).shape[-1]
            for lr in self.learners.values()
            if lr.stage.credit
        )
        logs: dict[str, float] = {}
        while self._pending and (ended or sum(w.shape[-1] for w in self._pending[1:]) >= lags):
            logs = self._step(self._credited_first_window(), imitate, kickstart)
            self._pending.pop(0)
        return logs

    def _credited_first_window(self) -> TensorDictBase:
        """The oldest pending window (a copy) with each stage's reward plus the credit its decisions are owed
        by the pending slots, clipped to the env's reward range."""
        window = self._pending[0].clone()
        length = window.shape[-1]
        for learner in self.learners.values():
            stage = learner.stage
            if stage.credit is None:
                continue
            credit = torch.cat([w.get(("next", *stage.credit)) for w in self._pending], 1)
            reward = window.get(("next", *stage.reward))
            owed = owed_credit(credit)[:, :length, ..., None]
            window.set(("next", *stage.reward), (reward + owed).clamp(-REWARD_CLIP, REWARD_CLIP))
        return window

    def _step(self, batch: TensorDictBase, imitate: bool = False, kickstart: float = 0.0) -> dict[str, float]:
        """One A2C (or imitation) step per stage on a [B, T] window of transitions."""
        logs = {}
        phase = "imitate" if imitate else "train"
        for learner in self.learners.values():
            for _ in range(learner.cfg.imitation_epochs if imitate else 1):
                stepped = learner.update(batch, imitate, kickstart)
            for name, value in stepped.items():
                logs[f"{phase}/{learner.stage.group}/{learner.stage.name}/{name}"] = value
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
