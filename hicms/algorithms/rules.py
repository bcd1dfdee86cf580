"""Rule-based policies of the paper: NCMS (downlink when a station is visible, else hold) and BTS (uniform
random over the feasible actions). Both are TensorDictModules over the env's masks, like the learned actors."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from hicms.env.structures import Stage


class MaskedRulePolicy(TensorDictModuleBase):
    """Writes every stage's action from its mask alone."""

    def __init__(self, stages: list[Stage], rule: str, generator: torch.Generator | None = None):
        super().__init__()
        if rule not in ("first_feasible", "uniform"):
            raise ValueError(f"rule={rule!r}: expected 'first_feasible' or 'uniform'")
        self.stages = stages
        self.rule = rule
        self.generator = generator
        self.in_keys = [s.mask for s in stages]
        self.out_keys = [s.action for s in stages]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        for stage in self.stages:
            mask = tensordict.get(stage.mask)
            if self.rule == "first_feasible":
                # the lowest feasible index: downlink (0) before relays, hold (last) only when nothing else is
                score = mask.float() * torch.arange(mask.shape[-1], 0, -1, device=mask.device)
            else:
                noise = torch.rand(mask.shape, generator=self.generator, device=mask.device)
                score = (noise + 1e-6) * mask.float()
            tensordict.set(stage.action, score.argmax(-1))
        return tensordict
