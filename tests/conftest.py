"""Test-suite settings (one intra-op thread) and what several test files share: ``SMALL``, a training
configuration of a few seconds, and its contact plan.

The suite's tensors are small; on a 2-core machine a second thread per op costs more than it saves, and under
load it makes single ops (a batched QR, a tiny sort) tens of times slower.
"""

import pytest
import torch

torch.set_num_threads(1)

# K = 2 over 24 slots with updates every 6 slots, two scenarios per round
SMALL = [
    "scenario=k2",
    "time.n_slots=24",
    "algorithm.minibatch_slots=6",
    "train.envs=2",
    "train.progress=false",
    "eval.episodes=2",
    "train.checkpoint_every=1",
]


# some errors surface only while the plan is built: two slots keep that quick
FEW_SLOTS = ["time.n_slots=2"]


def plan_error(overrides: list[str]) -> str:
    """The ConfigError message that building the plan of ``overrides`` (over two slots) raises."""
    from hicms.config import ConfigError, compose, plan_config
    from hicms.network.contact_plan import build_contact_plan

    with pytest.raises(ConfigError) as info:
        build_contact_plan(plan_config(compose(overrides + FEW_SLOTS)))
    return str(info.value)


@pytest.fixture(scope="session")
def small_plan():
    from hicms.config import compose, plan_config
    from hicms.network.contact_plan import build_contact_plan

    return build_contact_plan(plan_config(compose(SMALL)))
