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

from hicms.config import ConfigError, build, integer_key, shipped, to_container


@dataclass(frozen=True)
class Registered:
    """What an algorithm's name fixes: learned or rule-based, its action structure, and its rule."""

    kind: str
    action_structure: str
    rule: str | None = None


REGISTRY = {
    "hicms": Registered("learned", "hierarchical"),
    "idms": Registered("learned", "independent"),
    "icms": Registered("learned", "flat"),
    "ncms": Registered("rule", "direct", "first_feasible"),
    "bts": Registered("rule", "flat", "uniform"),
    "cgr": Registered("rule", "flat"),
    "cgr_station": Registered("rule", "flat"),
}
LEARNED = tuple(n for n, r in REGISTRY.items() if r.kind == "learned")
RULE_BASED = tuple(n for n, r in REGISTRY.items() if r.kind == "rule")
ALGORITHMS = LEARNED + RULE_BASED
_STRUCTURE_KEYS = ("name", "kind", "action_structure", "rule")


@dataclass
class AlgorithmSpec:
    """The validated ``algorithm`` section: its name, kind, structure, rule and (learned) A2C settings."""

    name: str
    kind: str
    action_structure: str
    rule: str | None
    a2c: Any  # hicms.algorithms.a2c.A2CConfig; for rule-based algorithms too (a sweep may set its keys)

    @property
    def learned(self) -> bool:
        return self.kind == "learned"


def check_algorithm(cfg: Any) -> str:
    name = cfg.algorithm.name
    if name not in ALGORITHMS:
        raise ConfigError(f"algorithm.name={name!r}: unknown algorithm (known: {', '.join(ALGORITHMS)})")
    return name


def algorithm_spec(cfg: Any) -> AlgorithmSpec:
    """The ``algorithm`` section checked against the registry: a name's kind, structure and rule are fixed,
    so a result is never labelled with an algorithm it did not run."""
    name = check_algorithm(cfg)
    want = REGISTRY[name]
    section = to_container(cfg.algorithm)
    for key in ("kind", "action_structure", "rule"):
        expected = getattr(want, key)
        got = section.get(key)
        if got != expected:
            allowed = f"{expected!r}" if expected is not None else "absent"
            raise ConfigError(
                f"algorithm.{key}={got!r}: algorithm={name} is {allowed} (conf/algorithm/{name}.yaml)"
            )
    a2c = a2c_config(cfg)
    if a2c.imitate != "none" and want.kind != "learned":
        raise ConfigError(
            f"algorithm.imitate={a2c.imitate!r}: algorithm={name} learns nothing (hicms, idms and icms do)"
        )
    return AlgorithmSpec(name, want.kind, want.action_structure, want.rule, a2c)


def a2c_config(cfg: Any):
    """The A2C settings of the ``algorithm`` section. A rule-based algorithm's section has none of them but
    those a sweep sets for every algorithm (``algorithm.episodes=8``): they are checked against the shipped
    learner block's (conf/learner/a2c.yaml)."""
    from hicms.algorithms.a2c import A2CConfig

    values = {k: v for k, v in to_container(cfg.algorithm).items() if k not in _STRUCTURE_KEYS}
    if REGISTRY[check_algorithm(cfg)].kind != "learned":
        return shipped(A2CConfig, "learner/a2c.yaml", key="algorithm", **values)
    return build(A2CConfig, values, "algorithm")


@dataclass
class Agent:
    """A policy for the env, and the learner behind it for learned algorithms."""

    name: str
    policy: TensorDictModuleBase
    learner: Any = None


def build_agent(cfg: Any, env) -> Agent:
    """The policy of a composed config's algorithm for ``env`` (untrained for learned algorithms); the entry
    points build theirs from their checked run configuration (``agent_for``)."""
    return agent_for(algorithm_spec(cfg), env, integer_key(cfg, "seed", minimum=0))


def agent_for(spec: AlgorithmSpec, env, seed: int) -> Agent:
    """The policy of the checked algorithm ``spec`` for ``env``; a rule's random choices are seeded with
    ``seed``."""
    if spec.learned:
        from hicms.algorithms.a2c import MultiStageA2C

        learner = MultiStageA2C(env.stages(), spec.a2c).to(env.device)
        return Agent(spec.name, learner.policy, learner)
    if spec.name in ("cgr", "cgr_station"):
        from hicms.algorithms.cgr import CgrPolicy

        return Agent(spec.name, CgrPolicy(env, knows_stations=spec.name == "cgr_station"))
    from hicms.algorithms.rules import MaskedRulePolicy

    generator = torch.Generator(device=env.device).manual_seed(seed)
    return Agent(spec.name, MaskedRulePolicy(env.stages(), spec.rule, generator))
