"""The experts a learner imitates (``algorithm.imitate``, beyond the paper): behaviour cloning before A2C
drives the envs with the expert; kickstarting labels the learner's own states with the expert's choices."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from hicms.algorithms.cgr import CgrPolicy
from hicms.env.structures import expert_entry


def make_expert(env, name: str) -> CgrPolicy:
    """The expert ``name`` (``cgr`` or ``cgr_station``) over ``env``'s action structure."""
    return CgrPolicy(env, knows_stations=name == "cgr_station")


class ExpertLabels(TensorDictModuleBase):
    """Writes what ``expert`` would choose in each state beside the learner's actions
    (``structures.expert_entry``), with whether each choice takes effect, and acts on nothing: appended to
    the learner's policy, every collected transition carries the expert's label for kickstarting."""

    def __init__(self, expert: CgrPolicy):
        super().__init__()
        self.expert = expert
        self.in_keys = list(expert.in_keys)
        self.out_keys = [expert_entry(k, s) for k in expert.out_keys for s in ("", "counts")]

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        choice = self.expert(tensordict.select(*self.expert.in_keys))
        for key in self.expert.out_keys:
            action = choice.get(key)
            tensordict.set(expert_entry(key), action)
            counts = torch.ones_like(action, dtype=torch.bool)
            if key == ("cs", "action") and ("cs", "tms_action") in self.expert.out_keys:
                counts = (
                    choice.get(("cs", "tms_action")) == 0
                )  # the env's BMS takes effect under its own domain
            tensordict.set(expert_entry(key, "counts"), counts)
        return tensordict
