"""The paper's algorithms and our references behind one factory: ``build_agent(cfg, env)``.

Learned: HICMS (hierarchical A2C), IDMS (no IDLs), ICMS (one-level A2C with IDLs in the CS action set).
Rule-based: NCMS (downlink or hold), BTS (uniform over feasible actions), CGR (earliest-delivery routing over the
contact plan). The env's action structure comes from the same algorithm config, so each algorithm sees exactly
the action sets the paper defines for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from tensordict.nn import TensorDictModuleBase

from hicms.config import ConfigError, build, integer_key, to_container

LEARNED = ("hicms", "idms", "icms")
RULE_BASED = ("ncms", "bts", "cgr")
ALGORITHMS = LEARNED + RULE_BASED
_STRUCTURE_KEYS = ("name", "kind", "action_structure", "rule")


def check_algorithm(cfg: Any) -> str:
    name = cfg.algorithm.name
    if name not in ALGORITHMS:
        raise ConfigError(f"algorithm.name={name!r}: unknown algorithm (known: {', '.join(ALGORITHMS)})")
    return name


def a2c_config(cfg: Any):
    from hicms.algorithms.a2c import A2CConfig

    values = {k: v for k, v in to_container(cfg.algorithm).items() if k not in _STRUCTURE_KEYS}
    return build(A2CConfig, values, "algorithm")


@dataclass
class Agent:
    """A policy for the env, and the learner behind it for learned algorithms."""

    name: str
    policy: TensorDictModuleBase
    learner: Any = None


def build_agent(cfg: Any, env) -> Agent:
    """The policy of ``cfg.algorithm`` for ``env`` (untrained for learned algorithms)."""
    name = check_algorithm(cfg)
    if name in LEARNED:
        from hicms.algorithms.a2c import HierarchicalA2C

        learner = HierarchicalA2C(env.stages(), a2c_config(cfg)).to(env.device)
        return Agent(name, learner.policy, learner)
    if name == "cgr":
        from hicms.algorithms.cgr import CgrPolicy

        return Agent(name, CgrPolicy(env))
    from hicms.algorithms.rules import MaskedRulePolicy

    generator = torch.Generator(device=env.device).manual_seed(integer_key(cfg, "seed", minimum=0))
    return Agent(name, MaskedRulePolicy(env.stages(), cfg.algorithm.rule, generator))


def checkpoint_meta(cfg: Any, env) -> dict:
    """What a checkpoint must agree on with the run that loads it."""
    meta = {
        "algorithm": cfg.algorithm.name,
        "scenario": cfg.scenario.name,
        "action_structure": env.structure,
        "agents": {g: len(i) for g, i in env.group_index.items()},
        "share_params": bool(cfg.algorithm.share_params),
    }
    if env.structure == "hierarchical":
        meta["tms_state"] = env.setup.env.tms_state
    return meta
