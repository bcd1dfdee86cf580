"""Hand-computed slots of the relay credit readings (``env.relay_credit``) and the TMS feasibility reading
(``env.tms_aux_when``) on the three-satellite scenarios of ``tiny_scenarios``.

The paper's eq. BMS_pro / TMS_pro credit a relay decision (transmission mode 2) with the volume of the
missions the sender originated that the chosen relay delivers to a station, when the sender has no SGL in
that slot (Ce~ = 0). Satellites: 0 (D1, CS), 1 (D1, NCS), 2 (D2, CS); ISL 0-1, IDL 0-2; 1-Gbit missions
surviving 10 slots, so ``deferred_credit`` has L = 9 lags. Energy (tau = 100 s, as tests/test_env_hand.py):
E_o 500 J; sending V Gbit at R Mbps costs V * 1000 / R * 20 W, receiving it V * 1000 / R * 10 W; no sunlight.
Rewards are volumes / 6 Gbit.
"""

from __future__ import annotations

import pytest
import torch
from tiny_scenarios import (
    DOWN,
    HOLD,
    IDL,
    ISL,
    advance,
    battery_j,
    deferred_credit,
    held,
    metric,
    missions,
    one_intra_op_thread,  # noqa: F401 (autouse fixture)
    rewards,
    stored_gbit,
    tiny_env,
    tiny_plan,
)

approx = pytest.approx
LAGS = 9


def approx_j(values):
    return approx(values, rel=1e-12, abs=1e-7)


def approx_r(values):
    return approx(values, rel=1e-6, abs=1e-7)  # rewards are float32


def lags(paid: dict[int, float]) -> list[float]:
    """A satellite's deferred credit row: ``paid`` maps lag (1..L) to reward units."""
    return [paid.get(lag, 0.0) for lag in range(1, LAGS + 1)]


def flat(rows: list[list[float]]) -> list[float]:
    return [x for row in rows for x in row]


def assert_conserved(td) -> None:
    assert metric(td, "generated") == (
        metric(td, "completed") + metric(td, "expired") + metric(td, "dropped") + metric(td, "stored")
    )


# ------------------------------------------------------------------------------- store and forward (b)
@pytest.mark.parametrize("relay_credit", ["unconditional", "none", "store_forward"])
def test_a_relay_decision_without_sgl_is_credited_when_its_relay_downlinks(relay_credit):
    """Slot 0: satellite 1 (no SGL) sends its two missions over the ISL to satellite 0; slot 1: satellite 0
    sees the station and downlinks both (2 Gbit <= 6). Satellite 0 earns its 2 Gbit downlink under every
    reading; satellite 1 earns 2 Gbit: unconditionally in slot 1 (today's credit), not at all under "none"
    (the same-slot X~ is 0 under one hop per slot), and under "store_forward" as a credit of slot 1 paid to
    its decision one slot before."""
    plan = tiny_plan(2, visible=[[False] * 3, [True, False, False]], isl=[True, False], sunlit_s=0.0)
    env, td = tiny_env(plan, missions((2, 0, 1, 0)), relay_credit=relay_credit)
    deferred = relay_credit == "store_forward"
    assert (("cs", "deferred_credit") in env.full_reward_spec.keys(True)) == deferred

    td = advance(env, td, [ISL, ISL, HOLD])  # satellite 0 is empty: its only action, the ISL, offers nothing
    assert held(env) == [(0, 1, 0, 10)] * 2
    assert rewards(env, td) == approx_r([0.0, 0.0, 0.0])
    if deferred:
        assert env.state["credit_slot"][0][env.state["holder"][0] == 0].tolist() == [0, 0]
        assert deferred_credit(env, td) == [lags({})] * 3

    td = advance(env, td, [DOWN, HOLD, HOLD])
    assert held(env) == []
    now = {"unconditional": 2 / 6, "none": 0.0, "store_forward": 0.0}[relay_credit]
    assert rewards(env, td) == approx_r([2 / 6, now, 0.0])
    if deferred:
        assert flat(deferred_credit(env, td)) == approx_r(flat([lags({}), lags({1: 2 / 6}), lags({})]))
    assert metric(td, "completed") == 2
    assert_conserved(td)


@pytest.mark.parametrize("relay_credit", ["unconditional", "store_forward"])
def test_a_sender_that_had_an_sgl_earns_no_relay_credit(relay_credit):
    """As above, but satellite 1 sees the station in slot 0 and relays anyway (Ce~ > 0): eq. BMS_pro pays
    nothing for the relay decision; today's unconditional credit pays it in slot 1."""
    plan = tiny_plan(2, visible=[[False, True, False], [True, False, False]], isl=[True, False], sunlit_s=0.0)
    env, td = tiny_env(plan, missions((2, 0, 1, 0)), relay_credit=relay_credit)
    td = advance(env, td, [ISL, ISL, HOLD])
    td = advance(env, td, [DOWN, HOLD, HOLD])
    assert metric(td, "completed") == 2
    if relay_credit == "unconditional":
        assert rewards(env, td) == approx_r([2 / 6, 2 / 6, 0.0])
    else:
        assert rewards(env, td) == approx_r([2 / 6, 0.0, 0.0])
        assert deferred_credit(env, td) == [lags({})] * 3


@pytest.mark.parametrize("relay_credit", ["unconditional", "store_forward"])
def test_a_further_hop_forfeits_the_credit_and_relayed_missions_credit_no_one_else(relay_credit):
    """Slot 0: satellite 2 (no SGL) sends its mission over the IDL to satellite 0 (a creditable decision);
    slot 1: satellite 0 sends it on over the ISL to satellite 1 (not its own mission: no credit for
    satellite 0, and satellite 2's chosen relay did not deliver it); slot 2: satellite 1 downlinks it.
    Only the unconditional reading credits satellite 2."""
    plan = tiny_plan(
        3,
        visible=[[False] * 3, [False] * 3, [False, True, False]],
        idl=[True, False, False],
        isl=[False, True, False],
        sunlit_s=0.0,
    )
    env, td = tiny_env(plan, missions((1, 0, 2, 1)), relay_credit=relay_credit)
    td = advance(env, td, [IDL, HOLD, IDL])
    assert held(env) == [(0, 2, 1, 10)]
    td = advance(env, td, [ISL, ISL, HOLD])
    assert held(env) == [(1, 2, 1, 10)]
    if relay_credit == "store_forward":
        assert env.state["credit_slot"][0][env.state["holder"][0] == 1].tolist() == [-1]
    td = advance(env, td, [HOLD, DOWN, HOLD])
    assert metric(td, "completed") == 1 and metric(td, "completed_matrix") == [[0, 1], [0, 0]]
    if relay_credit == "unconditional":
        assert rewards(env, td) == approx_r([0.0, 1 / 6, 1 / 6])
    else:
        assert rewards(env, td) == approx_r([0.0, 1 / 6, 0.0])
        assert deferred_credit(env, td) == [lags({})] * 3


def test_a_tms_relay_over_the_idl_is_credited_when_the_partner_downlinks_later():
    """HICMS. Slot 0: satellite 2's TMS picks the auxiliary domain (no SGL) and sends its mission over the
    IDL; slot 1 satellite 0 holds (no link); slot 2 it downlinks (eq. TMS_pro: the partner's BMS chooses the
    downlink). The credit, 1 Gbit, is paid in slot 2 to satellite 2's decision two slots before; both of its
    stages read it from ("cs", "deferred_credit")."""
    plan = tiny_plan(
        3, visible=[[False] * 3, [False] * 3, [True, False, False]], idl=[True, False, False], sunlit_s=0.0
    )
    env, td = tiny_env(plan, missions((1, 0, 2, 1)), structure="hierarchical", relay_credit="store_forward")
    assert [s.credit for s in env.stages()] == [("cs", "deferred_credit")] * 2 + [("ncs", "deferred_credit")]
    td = advance(env, td, [IDL, HOLD, IDL])
    assert td["cs", "bms_active"][0, :, 0].tolist() == [False, False]
    td = advance(env, td, [HOLD, HOLD, HOLD])
    td = advance(env, td, [DOWN, HOLD, HOLD])
    assert rewards(env, td) == approx_r([1 / 6, 0.0, 0.0])
    assert td["cs", "tms_reward"][0, :, 0].tolist() == approx_r([1 / 6, 0.0])
    assert flat(deferred_credit(env, td)) == approx_r(flat([lags({}), lags({}), lags({2: 1 / 6})]))


# ------------------------------------------------------------------------------- same slot (a)
@pytest.mark.parametrize("sender_sees_station", [False, True])
def test_same_slot_relay_sends_on_what_its_spare_sgl_capacity_allows(sender_sees_station):
    """SGL 30 Mbps (3 Gbit a slot). Satellite 0 downlinks its own mission (1 Gbit, its whole queue), accepts
    satellite 1's three over the ISL (100 Mbps) and sends two of them on in the slot (3 - 1 = 2 Gbit spare);
    the third stays with satellite 0. Satellite 1 earns the 2 Gbit its relay delivered, unless it could have
    downlinked itself (Ce~ > 0); satellite 0 earns its 3 Gbit downlink."""
    plan = tiny_plan(
        1, visible=[True, sender_sees_station, False], sgl_rate_mbps=30.0, isl=True, sunlit_s=0.0
    )
    env, td = tiny_env(plan, missions((1, 0, 0, 0), (3, 0, 1, 0)), relay_credit="same_slot")
    td = advance(env, td, [DOWN, ISL, HOLD])
    assert held(env) == [(0, 1, 0, 10)]
    assert rewards(env, td) == approx_r([3 / 6, 0.0 if sender_sees_station else 2 / 6, 0.0])
    # sat 0: 200000 - 500 - 3000/30*20 (2000, its downlinks) - 3000/100*10 (300, receiving) = 197200
    # sat 1: 100000 - 500 - 3000/100*20 (600) = 98900
    assert battery_j(env) == approx_j([197200.0, 98900.0, 199500.0])
    assert metric(td, "completed") == 3 and metric(td, "slot_completed") == 3
    assert metric(td, "completed_by_deliverer") == [3, 0] and metric(td, "completed_matrix") == [
        [3, 0],
        [0, 0],
    ]
    assert_conserved(td)


def test_same_slot_relay_sends_on_only_what_its_energy_above_e_min_allows():
    """Satellite 0: E_max 4 kJ, E_min 1 kJ, at 3000 J; SGL 60 Mbps (1 Gbit costs 333.33 J). Its own downlink
    (333.33 J) and receiving satellite 1's four missions (4000/100*10 = 400 J) leave 3000 - 500 - 333.33 -
    400 - 1000 = 766.67 J above E_min: two sent on (666.67 J), the third would take 1000 J. The 5 Gbit of
    spare SGL capacity do not bind."""
    plan = tiny_plan(1, visible=[True, False, False], isl=True, sunlit_s=0.0)
    env, td = tiny_env(
        plan,
        missions((1, 0, 0, 0), (4, 0, 1, 0)),
        relay_credit="same_slot",
        cs_battery_kj=4.0,
        initial_battery_fraction=0.75,
    )
    td = advance(env, td, [DOWN, ISL, HOLD])
    assert held(env) == [(0, 1, 0, 10)] * 2
    assert rewards(env, td) == approx_r([3 / 6, 2 / 6, 0.0])
    # sat 0: 3000 - 500 - 1000/60*20 - 400 - 2000/60*20 = 1100 >= E_min; sat 1: 75000 - 500 - 4000/100*20
    assert battery_j(env) == approx_j([1100.0, 73700.0, 2500.0])
    assert battery_j(env)[0] >= 1000.0
    assert_conserved(td)


@pytest.mark.parametrize("relay_credit", ["unconditional", "same_slot"])
def test_same_slot_relay_sends_on_only_what_its_storage_accepted(relay_credit):
    """Relay satellite 1: B_max 3 Gbit, holds 2, downlinks both (SGL 60 Mbps), so it accepts 3 - 2 + 2 = 3 of
    satellite 0's five missions (no SGL for satellite 0); the two rejected are satellite 0's penalty. Under
    "same_slot" it sends the three on (4 Gbit spare capacity would take four): satellite 0 earns 3 - 2 Gbit,
    satellite 1 its 5 Gbit. One hop per slot keeps the three at satellite 1."""
    plan = tiny_plan(1, visible=[False, True, False], isl=True, sunlit_s=0.0)
    env, td = tiny_env(
        plan, missions((5, 0, 0, 0), (2, 0, 1, 0)), relay_credit=relay_credit, ncs_storage_gbit=3.0
    )
    td = advance(env, td, [ISL, DOWN, HOLD])
    if relay_credit == "same_slot":
        assert stored_gbit(env) == [2.0, 0.0, 0.0]
        assert rewards(env, td) == approx_r([(3 - 2) / 6, 5 / 6, 0.0])
        # sat 1: 100000 - 500 - 5000/60*20 (1666.67) - 3000/100*10 (300)
        assert battery_j(env) == approx_j([198500.0, 100000 - 500 - 5000 / 3 - 300, 199500.0])
        assert metric(td, "completed") == 5
    else:
        assert stored_gbit(env) == [2.0, 3.0, 0.0]
        assert rewards(env, td) == approx_r([-2 / 6, 2 / 6, 0.0])
        assert metric(td, "completed") == 2
    assert_conserved(td)


def test_same_slot_relay_whose_own_queue_did_not_go_out_whole_sends_nothing_on():
    """SGL 30 Mbps: satellite 0 sends three of its four missions; the missions it accepts from satellite 1
    queue behind its fourth, so none goes on in the slot and satellite 1 earns nothing."""
    plan = tiny_plan(1, visible=[True, False, False], sgl_rate_mbps=30.0, isl=True, sunlit_s=0.0)
    env, td = tiny_env(plan, missions((4, 0, 0, 0), (2, 0, 1, 0)), relay_credit="same_slot")
    td = advance(env, td, [DOWN, ISL, HOLD])
    assert held(env) == [(0, 0, 0, 10)] + [(0, 1, 0, 10)] * 2
    assert rewards(env, td) == approx_r([3 / 6, 0.0, 0.0])
    assert metric(td, "completed") == 3
    assert_conserved(td)


# ------------------------------------------------------------------------------- TMS feasibility
@pytest.mark.parametrize("aux_when", ["always", "no_station"])
def test_tms_auxiliary_domain_under_no_station_needs_the_cs_without_a_station(aux_when):
    """Slot 0: satellite 0 sees the station and has the IDL; slot 1: it has only the IDL. Satellite 2 (never
    a station) keeps its IDL. Under "no_station" satellite 0's auxiliary domain is masked in slot 0 only."""
    plan = tiny_plan(2, visible=[[True, False, False], [False] * 3], idl=True, sunlit_s=0.0)
    env, td = tiny_env(plan, missions((1, 0, 0, 0)), structure="hierarchical", tms_aux_when=aux_when)
    # TMS mask columns: own domain, the auxiliary domain, hold
    station = aux_when == "always"
    assert td["cs", "tms_action_mask"][0].tolist() == [[True, station, False], [False, True, False]]
    td = advance(env, td, [DOWN, HOLD, IDL])
    assert td["cs", "tms_action_mask"][0].tolist() == [[False, True, False], [False, True, False]]
    if aux_when == "no_station":  # the env refuses the masked choice
        td = env.reset()
        td["cs", "tms_action"] = torch.tensor([[1, 1]])
        td["cs", "action"] = torch.tensor([[0, 5]])
        with pytest.raises(ValueError, match="masked"):
            env.step(td)
