"""Contact graph routing (CGR) as a baseline: each satellite forwards along the route of earliest delivery.

CGR, as in NASA/JPL's ION, knows the deterministic contact plan and sends each bundle along the route that
delivers it earliest, if that is before the bundle expires. Here the contact plan is the env's own
(``env.tables``: downlinks to the best visible station, ISLs and IDLs with their per-slot feasibility and
rates) and the route search is a backward dynamic program over the time-expanded graph
(``hicms.env.routes.earliest_delivery``), vectorized over satellites, once per scenario: for every (slot,
satellite) the earliest slot at which data held there reaches a station, and the first step of that route.
Each slot each satellite takes that first step, one choice as the env allows, and the env sends its queue over
it in serving order.

Where this approximates ION's CGR (docs/cgr.md has the details):
- a dynamic program on the time-expanded graph instead of Dijkstra on the contact graph: with one hop per slot
  and slot-long contacts both find the same earliest delivery (ties here go to fewer hops); any station ends a
  route (anycast);
- no contact volume bookkeeping: routes ignore other satellites' traffic and contacts' residual volume;
  contention is settled by the env (a relay accepts while its storage and energy allow);
- waiting only where no link is feasible, since the env masks hold otherwise (``wait="idle"``), so every route
  is one the env can execute;
- one choice per satellite and slot: all its missions share the same earliest delivery, so that route serves
  each mission that can still meet its deadline (remaining survival); those that cannot are sent along anyway
  (the env has no voluntary hold; ION would keep them in limbo until they expire);
- energy is not part of the route choice (the env cuts a transmission to what the battery allows);
- under faults (``faults.*``, beyond the paper) routes stay those of the nominal plan, and a satellite whose
  next hop is down in the slot (its mask says so) replans from where it is: the best first step among the
  links up now, towards the nominal routes of the next slot, as ION does after a contact fails. CGR never
  knows a future fault, and a route whose next hop is up is kept (the replanned step is then the same).
- ``algorithm=cgr_station`` (beyond ION) also knows which stations are up now, as a ground segment could tell
  it: whenever that changes, it plans its routes again from the current slot on the nominal plan without the
  contacts of the stations down now (as if they stayed down), and replans a down next hop as CGR does.

Example:
    >>> from hicms.env import make_env
    >>> env = make_env(["scenario=k2", "env.action_structure=flat"])
    >>> policy = CgrPolicy(env)
    >>> td = env.rollout(env.plan.n_slots, policy)
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from hicms.env import structures
from hicms.env.routes import EarliestDelivery, StationAwareRoutes, earliest_delivery


class CgrPolicy(TensorDictModuleBase):
    """Writes ``("cs", "action")`` and ``("ncs", "action")`` (and under the hierarchy ``("cs", "tms_action")``)
    from the earliest-delivery routes.

    A TensorDictModule like the other rule policies: ``policy(tensordict)`` reads the slot from
    ``("metrics", "slot")`` (e.g. in ``env.rollout(T, policy)``); ``policy(tensordict, env)`` reads it from
    ``env.state``. CGR is the flat structure's (``env.action_structure=flat``: a CS chooses among its
    downlink, ISLs and IDLs in one action); under the others, where it serves as a learner's expert
    (``algorithm.imitate``), it routes over what the masks allow and writes its choice as their actions
    (``structures.choice_to_stages``: the hierarchy's TMS domain and BMS link; a CS without IDLs is read
    as an NCS), replanning every slot from the masks, which may allow less than the plan (the TMS's
    no-station reading).
    """

    def __init__(self, env, knows_stations: bool = False):
        super().__init__()
        self.structure = env.structure
        self.in_keys = [("metrics", "slot"), ("cs", "action_mask"), ("ncs", "action_mask")]
        self.out_keys = [("cs", "action"), ("ncs", "action")]
        if self.structure == "hierarchical":
            self.in_keys.append(("cs", "tms_action_mask"))
            self.out_keys.append(("cs", "tms_action"))
        self.n_aux = env.n_aux
        tables = env.tables  # the nominal plan, whatever the episode's faults
        self.routes: EarliestDelivery = earliest_delivery(tables, wait="idle")
        # with faults a slot's next hop may be down: replan from the masks (hicms.env.faults)
        self.replans = env.may_fault or self.structure != "flat"
        self.register_buffer("cs_index", tables.cs_index.clone())
        self.register_buffer("ncs_index", tables.ncs_index.clone())
        self.n_sats, self.n_choices = tables.feasible.shape[1:]
        choice = self.routes.choice  # [T, N] flat choice
        hold = tables.n_relays + 1
        ncs = choice[:, tables.ncs_index]
        # a CS's flat action set is the choice set; an NCS's is 0 downlink, 1..4 ISLs, 5 hold (it has no IDLs)
        # the plan's choices, taken as they are under the flat structure without faults (else it replans)
        self.register_buffer("cs_action", choice[:, tables.cs_index].clone())
        self.register_buffer("ncs_action", structures.choice_to_bms(ncs, hold))
        self.n_slots = tables.n_slots
        # cgr_station: the routes of each scenario planned for the stations up when they last changed
        self.knows_stations = knows_stations and env.may_fault
        # the replanner: it plans station-aware routes only when asked with the stations up
        self._station_routes = StationAwareRoutes(tables, env.plan.sgl_visible, self.routes)
        if self.knows_stations:
            self._station_up = lambda: env.station_up  # not a submodule: the env is not the policy's

    def forward(self, tensordict: TensorDictBase, env=None) -> TensorDictBase:
        if env is not None:
            slot = env.state["t"]
        elif ("metrics", "slot") in tensordict.keys(include_nested=True):
            slot = tensordict.get(("metrics", "slot"))
        else:
            raise KeyError(
                "CGR needs the slot: ('metrics', 'slot') is missing from the tensordict; "
                "call policy(tensordict, env) instead"
            )
        t = slot.long().clamp(0, self.n_slots - 1).to(self.cs_action.device)
        if self.replans:
            return self._replanned(tensordict, t.view(-1))
        tensordict.set(("cs", "action"), self.cs_action[t])
        tensordict.set(("ncs", "action"), self.ncs_action[t])
        return tensordict

    def _replanned(self, tensordict: TensorDictBase, t: torch.Tensor) -> TensorDictBase:
        """Each satellite's first step from the links its masks show up now ([B, N, L + 2] flat feasibility:
        a CS's flat mask, or its BMS mask and its TMS's IDLs; an NCS's downlink and ISLs) towards the routes
        of slot t + 1."""
        cs_mask, ncs_mask = tensordict.get(("cs", "action_mask")), tensordict.get(("ncs", "action_mask"))
        feasible = torch.zeros(
            t.shape[0], self.n_sats, self.n_choices, dtype=torch.bool, device=self.cs_action.device
        )
        feasible[:, self.cs_index, : cs_mask.shape[-1] - 1] = cs_mask[..., :-1].to(feasible.device)
        if self.structure == "hierarchical":  # the IDLs its TMS may take
            tms_mask = tensordict.get(("cs", "tms_action_mask")).to(feasible.device)
            aux = slice(structures.OWN_DOMAIN_CHOICES, structures.OWN_DOMAIN_CHOICES + self.n_aux)
            feasible[:, self.cs_index, aux] = tms_mask[..., 1 : 1 + self.n_aux]
        feasible[:, self.ncs_index, : ncs_mask.shape[-1] - 1] = ncs_mask[..., :-1].to(feasible.device)
        up = self._station_up()[torch.arange(t.shape[0], device=t.device), t] if self.knows_stations else None
        _, choice = self._station_routes.first_step(feasible, t, up)
        hold = self.n_choices - 1
        cs = choice[:, self.cs_index].to(cs_mask.device)
        if self.structure == "hierarchical":
            tms, cs = structures.choice_to_stages(cs, cs_mask, self.n_aux, hold)
            tensordict.set(("cs", "tms_action"), tms)
        elif self.structure != "flat":
            cs = structures.choice_to_bms(cs, hold)
        tensordict.set(("cs", "action"), cs)
        ncs = structures.choice_to_bms(choice[:, self.ncs_index], hold)
        tensordict.set(("ncs", "action"), ncs.to(ncs_mask.device))
        return tensordict
