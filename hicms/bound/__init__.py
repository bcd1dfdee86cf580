"""A proven upper bound on completed missions: an LP relaxation of the CMS problem, solved with HiGHS.

``python -m hicms.bound scenario=k3 mode=common seed=0`` draws the episode's missions exactly as the env does
for that seed (batch entry 0), builds the relaxation on the time-expanded network and prints the bound.
docs/bound.md states the program and why each relaxation only loosens it. In short, per satellite and slot:
storage at the slot's start <= B_max and the env's acceptance rule (held - downlinked + received <= B_max);
one transmit link, relaxed to sum over links of volume / capacity <= 1; energy spent <= the headroom above
E_min (its concave envelope where the battery may have fallen below E_min + E_o); battery dynamics with
harvest, the clip at E_max a free spill. Missions move on the env's own links, at most one hop per slot and
only before their deadline, and are fractional; expiry and drops are free disposal.

Two formulations of the same relaxation:
- ``paths`` (default): one supply row per (class, creation slot, origin) and one column per route, generated
  by a pricing dynamic program over the time-expanded graph (column generation). Nothing is aggregated beyond
  identical missions, so this is the exact fractional relaxation, and its master LP stays small;
- ``arcs``: arc flows per commodity, commodities grouped by (class, creation window); windows longer than a
  slot only lengthen survival (a looser bound), ``bound.window_share=0`` is exact. The exact ILP
  (``bound.ilp``: integer missions, binary link choices) uses this form with one-slot windows: tiny scenarios.

The reported bound is a Lagrangian certificate, valid for any dual vector y whatever the solver's tolerances:
the coupling rows priced by y, plus every column's (or route's, via the pricing program) best reduced profit.
"""

from __future__ import annotations

import math
from typing import Any

from hicms.bound.arcs import arc_program, solve_arcs
from hicms.bound.paths import solve_paths
from hicms.bound.program import (
    BoundConfig,
    certified_bound,
    episode_missions,
    group_missions,
    initial_battery_j,
    window_slots,
)
from hicms.config import ConfigError, build, to_container

__all__ = [
    "BoundConfig",
    "arc_program",
    "bound_config",
    "certified_bound",
    "episode_bound",
    "episode_missions",
    "group_missions",
    "initial_battery_j",
    "solve_arcs",
    "solve_paths",
    "window_slots",
]


def episode_bound(env: Any, cfg: BoundConfig, batch: int = 0, integer: bool = False) -> dict[str, Any]:
    """Bound (or, with integer=True, the exact optimum) for the missions of the env's last reset, on the plan
    as it happens in that episode (under faults its realized plan: the bound knows every fault)."""
    tables = env.episode_tables(batch)
    missions = episode_missions(env.missions, batch, tables.n_slots)
    initial = initial_battery_j(env)
    if integer:
        res = solve_arcs(tables, env.classes, missions, initial, cfg, integer=True)
    elif cfg.method == "paths":
        res = solve_paths(tables, env.classes, missions, initial, cfg)
    else:
        res = solve_arcs(tables, env.classes, missions, initial, cfg)
    return {
        "generated": int(missions["created"].shape[0]),
        "bound_completed": res.bound,
        # completions are whole: the floor of a bound is a bound (1e-6 absorbs rounding in the certificate)
        "bound_completed_int": int(math.floor(res.bound + 1e-6)) if math.isfinite(res.bound) else None,
        "objective": res.objective,
        "completed_by_class": res.completed_by_class,
        "status": res.status,
        "solve_s": res.solve_s,
        **res.details,
    }


def bound_config(cfg: Any) -> BoundConfig:
    data = to_container(cfg)
    if "bound" not in data:
        raise ConfigError("bound: missing section (conf/config.yaml)")
    return build(BoundConfig, data["bound"], "bound")
