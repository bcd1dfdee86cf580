"""Action structures of the paper's algorithms: which choices each group sees and how they map to links.

Per satellite the step takes one flat choice c: 0 downlink ("self"), 1..4 ISL relays, 5..4+A IDL partners,
L+1 = 5+A hold. A BMS action set is {downlink, 4 ISLs, hold}; the TMS set is {own domain, each auxiliary domain,
hold}. Hold is feasible only when nothing else is, so no mask row is all False. ``Stage`` is the contract
between the env and its policies: where each decision stage's observation, mask, action and reward live.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

OWN_DOMAIN_CHOICES = (
    5  # flat choices 0..4 stay in the satellite's domain: downlink and its 4 ISLs; IDLs follow
)
BMS_ACTIONS = OWN_DOMAIN_CHOICES + 1  # and hold
# each entity's features in an observation: the paper's B~, E~, Ce~ and Rs~ (docs/model.md); beyond the paper,
# ``env.observation=lookahead`` adds the slots to the satellite's next station contact in the plan, and
# ``env.observation=station_state`` the slots to its next contact with a station that is up now and
# ``env.observation=route`` the slots to the earliest delivery of data held there, over CGR's routes
PAPER_FEATURES = ("storage", "energy", "sgl_rate", "remaining_survival")
LOOKAHEAD_FEATURES = (*PAPER_FEATURES, "slots_to_contact")
STATION_STATE_FEATURES = (*PAPER_FEATURES, "slots_to_up_station")
ROUTE_FEATURES = (*PAPER_FEATURES, "slots_to_delivery")
FEATURES = {
    "paper": PAPER_FEATURES,
    "lookahead": LOOKAHEAD_FEATURES,
    "station_state": STATION_STATE_FEATURES,
    "route": ROUTE_FEATURES,
}


def with_hold(mask: torch.Tensor) -> torch.Tensor:
    """Append the hold column: True exactly where no other action is feasible."""
    return torch.cat((mask, ~mask.any(-1, keepdim=True)), -1)


def bms_mask(feasible: torch.Tensor, direct_only: bool) -> torch.Tensor:
    """[..., 6] from flat feasibility [..., L+2]: downlink and the 4 ISLs (ISLs dropped for direct-only)."""
    base = feasible[..., :OWN_DOMAIN_CHOICES].clone()
    if direct_only:
        base[..., 1:] = False
    return with_hold(base)


def tms_mask(feasible: torch.Tensor, n_aux: int, aux_when: str = "always") -> torch.Tensor:
    """[..., A+2]: own domain (any BMS choice), each auxiliary domain (its IDL), hold. With ``aux_when =
    "no_station"`` an auxiliary domain is feasible only while the CS's own downlink is not (no station in
    view): the IDL then competes with the ISLs, not with a downlink that pays at once (docs/model.md)."""
    own = feasible[..., :OWN_DOMAIN_CHOICES].any(-1, keepdim=True)
    aux = idl_columns(feasible, n_aux)
    if aux_when == "no_station":
        aux = aux & ~feasible[..., :1]
    return with_hold(torch.cat((own, aux), -1))


def idl_columns(flat: torch.Tensor, n_aux: int) -> torch.Tensor:
    """The IDL partners' columns [..., A] of a flat per-choice tensor [..., L+2]."""
    return flat[..., OWN_DOMAIN_CHOICES : OWN_DOMAIN_CHOICES + n_aux]


def flat_mask(feasible: torch.Tensor) -> torch.Tensor:
    """[..., L+2]: downlink, ISLs and IDLs in one set (ICMS)."""
    return with_hold(feasible[..., :-1])


def bms_to_choice(action: torch.Tensor, n_relays: int) -> torch.Tensor:
    """BMS index (5 = hold) to the flat choice (L+1 = hold)."""
    return torch.where(action == BMS_ACTIONS - 1, n_relays + 1, action)


def tms_to_choice(tms: torch.Tensor, bms_choice: torch.Tensor, n_aux: int, n_relays: int) -> torch.Tensor:
    """TMS own domain defers to the BMS choice; auxiliary slot a (1-based) is the flat IDL choice 4 + a; then
    hold."""
    idl = OWN_DOMAIN_CHOICES - 1 + tms
    return torch.where(tms == 0, bms_choice, torch.where(tms <= n_aux, idl, n_relays + 1))


def choice_to_stages(
    choice: torch.Tensor, bms_mask: torch.Tensor, n_aux: int, hold: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """A CS's flat choice (``hold`` = L + 1) as the hierarchy's TMS and BMS actions, what ``tms_to_choice``
    maps back: a downlink or ISL is the own domain and that BMS action; IDL a is auxiliary slot a, the BMS
    taking its first allowed action (inactive: the env ignores it); hold is both stages' hold."""
    own = OWN_DOMAIN_CHOICES
    is_idl = (choice >= own) & (choice < own + n_aux)
    tms = torch.where(is_idl, choice - own + 1, torch.where(choice == hold, n_aux + 1, 0))
    first_allowed = bms_mask.long().argmax(-1)
    return tms, torch.where(is_idl, first_allowed, choice_to_bms(choice, hold))


def choice_to_bms(choice: torch.Tensor, hold: int) -> torch.Tensor:
    """A flat downlink, ISL or hold (``hold`` = L + 1) as the BMS action, what ``bms_to_choice`` maps back:
    the same indices, hold last."""
    return torch.where(choice == hold, BMS_ACTIONS - 1, choice)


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
    n_features: int = len(PAPER_FEATURES)  # feature types per entity of its observation [..., n, F, E]

    @property
    def key(self) -> str:
        return f"{self.group}_{self.name}"

    def entry(self, name: str) -> tuple[str, str]:
        return (self.group, f"{self.name}_{name}")

    @property
    def expert_action(self) -> tuple[str, str]:
        return expert_entry(self.action)

    @property
    def expert_counts(self) -> tuple[str, str]:
        return expert_entry(self.action, "counts")


def expert_entry(action: tuple[str, str], suffix: str = "") -> tuple[str, str]:
    """Where an expert's choice for the ``action`` entry lies beside the learner's (kickstarting), or with
    ``suffix="counts"`` whether that choice takes effect (a CS's BMS choice only under its own domain)."""
    group, name = action
    return (group, f"expert_{name}" + (f"_{suffix}" if suffix else ""))
