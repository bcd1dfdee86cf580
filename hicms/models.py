"""The paper's actor and critic networks as TensorDictModules, one set of parameters per agent.

Each network reads a joint state [..., n_agents, 4, E] (4 feature types x E entities: the satellite and its
relays; a fifth feature type under ``env.observation=lookahead``, ``station_state`` or ``route``, beyond the paper), passes each feature type
through its own FC input layer, concatenates the outputs, applies one more FC layer (ReLU throughout) and ends
in a linear head: logits for a masked softmax (actor) or a value (critic). Parameters are stacked over agents
and applied in one batched matmul per layer, as TorchRL's ``MultiAgentMLP(share_params=False)`` does;
``share_params=True`` uses one set for the whole group.
"""

from __future__ import annotations

import math

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import MaskedCategorical, ProbabilisticActor

from hicms.env.structures import PAPER_FEATURES, Stage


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
    """The weights W_i [n_in, n_out] and biases b_i of one layer, one set per agent (or one shared set), over
    optional lead dims (the feature branch), orthogonally initialised; ``FourBranchNet`` applies them."""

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


class FourBranchNet(nn.Module):
    """Four FC input branches (one per feature type; ``n_features`` of them beyond the paper), concatenated,
    one FC layer, a linear head.

    The layers run agent-major: every row of the batch (its leading dims flattened, M rows) passes each
    agent's (and branch's) weights in one ``bmm`` over agents, activations stay in that [agents, M, width]
    layout between layers (one reordering, where the branches are concatenated), and bias and ReLU are
    applied in place. This is the arithmetic of ``einsum("...ni,nio->...no")`` layer by layer, bit for bit,
    with fewer copies of the activations (docs/performance.md)."""

    def __init__(
        self,
        n_agents: int,
        n_entities: int,
        n_out: int,
        branch_width: int,
        hidden_width: int,
        share_params: bool,
        head_gain: float,
        n_features: int = len(PAPER_FEATURES),
    ):
        super().__init__()
        relu_gain = math.sqrt(2.0)
        self.branches = AgentLinear(
            n_agents, n_entities, branch_width, share_params, relu_gain, lead=(n_features,)
        )
        self.joint = AgentLinear(n_agents, n_features * branch_width, hidden_width, share_params, relu_gain)
        self.head = AgentLinear(n_agents, hidden_width, n_out, share_params, head_gain)

    def forward(self, joint_state: torch.Tensor) -> torch.Tensor:
        """[..., n, 4, E] joint states -> [..., n, n_out]."""
        branches, joint, head = self.branches, self.joint, self.head
        *batch, n, f, e = joint_state.shape
        b, out = branches.weight.shape[-1], head.weight.shape[-1]
        if branches.weight.shape[0] == 1:  # one set for the group: the agents join the rows
            x = joint_state.reshape(-1, f, e).transpose(0, 1)  # [f, M n, E]
            x = torch.bmm(x, branches.weight[0]).add_(branches.bias[0]).relu_()  # [f, M n, b]
            x = x.permute(1, 0, 2).reshape(-1, f * b)  # [M n, 4 b]
            x = torch.mm(x, joint.weight[0]).add_(joint.bias[0, 0]).relu_()
            return torch.mm(x, head.weight[0]).add_(head.bias[0, 0]).view(*batch, n, out)
        x = joint_state.reshape(-1, n * f, e).transpose(0, 1)  # [n f, M, E]
        x = torch.bmm(x, branches.weight.view(n * f, e, b)).add_(branches.bias.view(n * f, 1, b)).relu_()
        x = x.view(n, f, -1, b).permute(2, 0, 1, 3).reshape(-1, n, f * b)  # [M, n, 4 b]
        x = torch.bmm(x.transpose(0, 1), joint.weight).add_(joint.bias).relu_()  # [n, M, h]
        x = torch.bmm(x, head.weight).add_(head.bias)  # [n, M, n_out]
        return x.transpose(0, 1).reshape(*batch, n, out)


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
        n_features=stage.n_features,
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
        stage.n_agents,
        stage.n_entities,
        1,
        branch_width,
        hidden_width,
        share_params,
        head_gain=1.0,
        n_features=stage.n_features,
    )
    return TensorDictModule(net, in_keys=[stage.observation], out_keys=[stage.entry("state_value")])


def make_policy(actors: dict[str, ProbabilisticActor]) -> TensorDictSequential:
    """All stages' actors in one module (TMS before BMS for the CSs, as the hierarchy decides)."""
    return TensorDictSequential(*actors.values())
