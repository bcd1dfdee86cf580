"""The paper's actor and critic networks as TensorDictModules, one set of parameters per agent.

Each network reads a joint state [..., n_agents, 4, E] (4 feature types x E entities: the satellite and its
relays), passes each feature type through its own FC input layer, concatenates the four outputs, applies one
more FC layer (ReLU throughout) and ends in a linear head: logits for a masked softmax (actor) or a value
(critic). Parameters are stacked over agents and applied in one batched matmul, as TorchRL's
``MultiAgentMLP(share_params=False)`` does; ``share_params=True`` uses one set for the whole group.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import MaskedCategorical, ProbabilisticActor

FEATURE_TYPES = 4


@dataclass(frozen=True)
class Stage:
    """One decision stage of one agent group: where its observation, mask, action and reward live."""

    group: str
    name: str  # "bms" or "tms"
    n_agents: int
    n_entities: int
    n_actions: int
    observation: tuple[str, str]
    mask: tuple[str, str]
    action: tuple[str, str]
    reward: tuple[str, str]
    active: tuple[str, str] | None  # a bool entry of ("next", ...) saying whether the action took effect
    # an entry of ("next", ...) [..., n, L]: relay credit paid to the decision of l = 1..L slots before
    credit: tuple[str, str] | None = None

    @property
    def key(self) -> str:
        return f"{self.group}_{self.name}"

    def entry(self, name: str) -> tuple[str, str]:
        return (self.group, f"{self.name}_{name}")


def batched_orthogonal(shape: tuple[int, ...], gain: float) -> torch.Tensor:
    """Independent orthogonal matrices over the leading dims (``nn.init.orthogonal_`` per matrix, in one QR)."""
    rows, cols = shape[-2:]
    flat = torch.randn(*shape[:-2], max(rows, cols), min(rows, cols))
    q, r = torch.linalg.qr(flat)
    q = q * torch.sign(torch.diagonal(r, dim1=-2, dim2=-1)).unsqueeze(-2)  # unique, uniformly distributed
    if rows < cols:
        q = q.transpose(-2, -1)
    return gain * q.contiguous()


class AgentLinear(nn.Module):
    """y_i = x_i W_i + b_i for each agent i (or one shared W), orthogonally initialised."""

    def __init__(
        self,
        n_agents: int,
        n_in: int,
        n_out: int,
        share_params: bool,
        gain: float,
        lead: tuple[int, ...] = (),
    ):
        super().__init__()
        copies = 1 if share_params else n_agents
        self.weight = nn.Parameter(batched_orthogonal((copies, *lead, n_in, n_out), gain))
        self.bias = nn.Parameter(torch.zeros(copies, *lead, 1, n_out))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # einsum lowers to one bmm over agents; a broadcast matmul would expand the weights to the batch
        lead = "f" if self.weight.dim() == 4 else ""
        bias = self.bias.squeeze(-2)
        if self.weight.shape[0] == 1:
            return torch.einsum(f"...n{lead}i,{lead}io->...n{lead}o", x, self.weight[0]) + bias[0]
        return torch.einsum(f"...n{lead}i,n{lead}io->...n{lead}o", x, self.weight) + bias


class FourBranchNet(nn.Module):
    """Four FC input branches (one per feature type), concatenated, one FC layer, a linear head."""

    def __init__(
        self,
        n_agents: int,
        n_entities: int,
        n_out: int,
        branch_width: int,
        hidden_width: int,
        share_params: bool,
        head_gain: float,
    ):
        super().__init__()
        relu_gain = math.sqrt(2.0)
        self.branches = AgentLinear(
            n_agents, n_entities, branch_width, share_params, relu_gain, lead=(FEATURE_TYPES,)
        )
        self.joint = AgentLinear(
            n_agents, FEATURE_TYPES * branch_width, hidden_width, share_params, relu_gain
        )
        self.head = AgentLinear(n_agents, hidden_width, n_out, share_params, head_gain)

    def forward(self, joint_state: torch.Tensor) -> torch.Tensor:
        # joint_state [..., n, 4, E] -> branches [..., n, 4, b] (the lead dim of the weights is the branch)
        x = torch.relu(self.branches(joint_state))
        x = torch.relu(self.joint(x.flatten(-2)))
        return self.head(x)


def make_actor(stage: Stage, branch_width: int, hidden_width: int, share_params: bool) -> ProbabilisticActor:
    """Masked-softmax actor: infeasible actions get probability 0."""
    net = FourBranchNet(
        stage.n_agents,
        stage.n_entities,
        stage.n_actions,
        branch_width,
        hidden_width,
        share_params,
        head_gain=0.01,
    )
    logits = TensorDictModule(net, in_keys=[stage.observation], out_keys=[stage.entry("logits")])
    return ProbabilisticActor(
        logits,
        in_keys={"logits": stage.entry("logits"), "mask": stage.mask},
        out_keys=[stage.action],
        distribution_class=MaskedCategorical,
        return_log_prob=True,
        log_prob_key=stage.entry("log_prob"),
    )


def make_critic(stage: Stage, branch_width: int, hidden_width: int, share_params: bool) -> TensorDictModule:
    """Linear-head critic writing the stage's state value."""
    net = FourBranchNet(
        stage.n_agents, stage.n_entities, 1, branch_width, hidden_width, share_params, head_gain=1.0
    )
    return TensorDictModule(net, in_keys=[stage.observation], out_keys=[stage.entry("state_value")])


def make_policy(actors: dict[str, ProbabilisticActor]) -> TensorDictSequential:
    """All stages' actors in one module (TMS before BMS for the CSs, as the hierarchy decides)."""
    return TensorDictSequential(*actors.values())
