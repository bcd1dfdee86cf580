"""Hand-computed slots of CmsEnv on the three-satellite scenarios of ``tiny_scenarios``.

Satellites: 0 (D1, CS, E_max 200 kJ, E_min 50 kJ, B_max 120 Gbit), 1 (D1, NCS, 100 kJ, 25 kJ, 60 Gbit
unless a test changes it), 2 (D2, CS). Energy model (docs/model.md), tau = 100 s: E_o = P_o tau = 500 J;
sending V Gbit at R Mbps costs V * 1000 / R * P_tx (P_tx = 20 W), receiving it V * 1000 / R * P_sr (10 W) at
the sender's rate; harvest P_h min(tau, sunlit) with P_h = 20 W, clipped at E_max. Every number below is
worked out in its comment.
"""

from __future__ import annotations

import pytest
from tiny_scenarios import (
    DOWN,
    HOLD,
    IDL,
    ISL,
    TinyDomain,
    advance,
    battery_j,
    class_index,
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


def approx_j(values):
    return approx(values, rel=1e-12, abs=1e-7)


def approx_r(values):
    return approx(values, rel=1e-6, abs=1e-7)  # rewards are float32


def test_downlink_serves_in_order_up_to_capacity_without_skipping():
    """SGL 30 Mbps: capacity 3 Gbit a slot. D1 missions 2 Gbit, D2 missions 1 Gbit.

    Slot 1 queue at satellite 0: B (D1, 2), X (D1, 2), C (D2, 1). B fits (2), X does not (4 > 3), and C, which
    alone would fit (2 + 1 = 3), is not skipped forward (dynamics.py docstring: strict serving order).
    Regression: relay targets were gathered from satellite 0's row for every satellite, so satellite 2's IDL
    send went to itself.
    """
    plan = tiny_plan(
        3,
        visible=[True, False, False],
        sgl_rate_mbps=30.0,
        idl=[True, False, False],
        sunlit_s=[[50, 30, 100], [100, 0, 100], [100, 0, 0]],
        d1=TinyDomain("CM", volume_gbit=2.0),
        d2=TinyDomain("OM", volume_gbit=1.0),
    )
    env, td = tiny_env(plan, missions((2, 0, 0, 0), (1, 1, 0, 0), (1, 0, 2, 1)))
    # masks at slot 0: satellite 0 may downlink or use the IDL; satellite 2 the IDL; satellite 1 only hold
    assert td["cs", "action_mask"][0].tolist() == [
        [True, False, False, False, False, True, False],
        [False, False, False, False, False, True, False],
    ]
    assert td["ncs", "action_mask"][0].tolist() == [[False, False, False, False, False, True]]
    assert stored_gbit(env) == [4.0, 0.0, 1.0]
    assert metric(td, "generated") == 3 and metric(td, "stored") == 3

    # slot 0: satellite 0 downlinks A (2 Gbit; B would make 4 > 3); satellite 2 sends C over the IDL
    td = advance(env, td, [DOWN, HOLD, IDL])
    # sat 0: 200000 - 500 - 2000/30*20 (1333.33) - 1000/100*10 (100, receiving C) + 50*20 (1000) = 199066.67
    # sat 1: 100000 - 500 + 30*20 = 100100 -> E_max 100000; sat 2: 200000 - 500 - 1000/100*20 + 2000 -> 200000
    assert battery_j(env) == approx_j([200000 - 500 - 4000 / 3 - 100 + 1000, 100000.0, 200000.0])
    # B and C stay with satellite 0, X (created at slot 1) is collected
    assert stored_gbit(env) == [2.0 + 1.0 + 2.0, 0.0, 0.0]
    assert held(env) == [(0, 0, 0, 10), (0, 0, 0, 11), (0, 2, 1, 10)]
    assert rewards(env, td) == approx_r([2 / 6, 0.0, 0.0])
    assert (metric(td, "completed"), metric(td, "slot_completed"), metric(td, "generated")) == (1, 1, 4)
    assert td["cs", "action_mask"][0].tolist() == [
        [True, False, False, False, False, False, False],
        [False, False, False, False, False, False, True],
    ]

    # slot 1: B (2) fits, X (4 > 3) stops the queue, C stays although it alone would fit
    td = advance(env, td, [DOWN, HOLD, HOLD])
    # sat 0: 199066.67 - 500 - 1333.33 + 2000 = 199233.33; sat 1: 100000 - 500; sat 2: 199500 + 2000 -> 200000
    assert battery_j(env) == approx_j([200000 - 1000 - 8000 / 3 - 100 + 3000, 99500.0, 200000.0])
    assert held(env) == [(0, 0, 0, 11), (0, 2, 1, 10)]
    assert stored_gbit(env) == [3.0, 0.0, 0.0]
    assert rewards(env, td) == approx_r([2 / 6, 0.0, 0.0])
    assert metric(td, "completed") == 2

    # slot 2: X (2) and C (3 <= 3) both fit: exactly the capacity; C credits its origin, satellite 2
    td = advance(env, td, [DOWN, HOLD, HOLD])
    # sat 0: 199233.33 - 500 - 3000/30*20 (2000) + 2000 = 198733.33; sat 1: 99000; sat 2: 200000 - 500
    assert battery_j(env) == approx_j([200000 - 1500 - 8000 / 3 - 2000 - 100 + 5000, 99000.0, 199500.0])
    assert held(env) == []
    assert rewards(env, td) == approx_r([3 / 6, 0.0, 1 / 6])
    assert metric(td, "completed") == 4 and metric(td, "completed_common") == 4
    assert metric(td, "completed_by_origin") == [3, 1] and metric(td, "completed_by_deliverer") == [4, 0]
    assert metric(td, "completed_matrix") == [[3, 1], [0, 0]]
    assert metric(td, "mcr") == 1.0
    assert metric(td, "cm_share_by_deliverer") == approx([0.75, 0.0])  # D1 delivered 3 CMs and 1 OM
    assert bool(td["done"][0]) and not bool(td["terminated"][0]) and bool(td["truncated"][0])


@pytest.mark.parametrize("scale", [6.0, 0.5])
def test_relay_out_of_storage_rejects_and_penalises_the_sender(scale):
    """Satellite 1 (B_max 3 Gbit) holds 2 Gbit and downlinks 1 (10 Mbps): free 3 - 2 + 1 = 2 Gbit.

    Satellite 0 offers 4 missions over the ISL (100 Mbps): 2 accepted, 2 Gbit rejected, the sender's penalty.
    Reward (Pr - Pe) / scale clipped to [-2, 2]: at scale 0.5, -4 -> -2 and 2 -> 2.
    """
    plan = tiny_plan(
        2, visible=[[False, True, False], [False, False, False]], sgl_rate_mbps=10.0, isl=True, sunlit_s=0.0
    )
    env, td = tiny_env(
        plan, missions((4, 0, 0, 0), (2, 0, 1, 0)), ncs_storage_gbit=3.0, reward_scale_gbit=scale
    )
    clip = lambda x: max(-2.0, min(2.0, x))  # noqa: E731

    td = advance(env, td, [ISL, DOWN, HOLD])
    assert stored_gbit(env) == [2.0, 3.0, 0.0]  # the relay is full, exactly at B_max
    assert held(env) == [(0, 0, 0, 10)] * 2 + [(1, 0, 0, 10)] * 2 + [(1, 1, 0, 10)]
    assert rewards(env, td) == approx_r([clip(-2 / scale), clip(1 / scale), 0.0])
    # the sender pays for all it sent, rejected missions included: 4000/100*20 = 800 J
    # sat 1: 100000 - 500 - 1000/10*20 (2000, downlink) - 2000/100*10 (200, receiving) = 97300
    assert battery_j(env) == approx_j([200000 - 500 - 800, 97300.0, 199500.0])
    assert (metric(td, "completed"), metric(td, "stored"), metric(td, "generated")) == (1, 5, 6)

    # slot 1: no SGL; each satellite's only action is the ISL, so they offer each other their queues. The full
    # relay (free 3 - 3 + 0 = 0; its own ISL outflow does not count) rejects both; satellite 0 accepts all 3
    td = advance(env, td, [ISL, ISL, HOLD])
    assert stored_gbit(env) == [5.0, 0.0, 0.0]
    assert held(env) == [(0, 0, 0, 10)] * 4 + [(0, 1, 0, 10)]
    assert rewards(env, td) == approx_r([clip(-2 / scale), 0.0, 0.0])
    # sat 0: 198700 - 500 - 2000/100*20 (400) - 3000/100*10 (300) = 197500; sat 1: 97300 - 500 - 600 = 96200
    assert battery_j(env) == approx_j([197500.0, 96200.0, 199000.0])
    assert metric(td, "completed") == 1 and metric(td, "stored") == 5


def test_sender_out_of_energy_is_cut_to_the_missions_above_e_min():
    """Satellite 1: E_max 4 kJ, E_min 1 kJ, starts at half (2000 J). SGL 50 Mbps: 1 Gbit costs 400 J.

    Slot 0 headroom 2000 - 500 - 1000 = 500 J: one mission (400 J) fits, the second (800 J) would not.
    Later slots have no headroom; the battery only pays E_o, is clamped at 0 and then harvests.
    """
    plan = tiny_plan(
        4,
        visible=[False, True, False],
        sgl_rate_mbps=50.0,
        sunlit_s=[[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 100, 0]],
    )
    env, td = tiny_env(plan, missions((4, 0, 1, 0)), ncs_battery_kj=4.0, initial_battery_fraction=0.5)
    assert battery_j(env) == approx_j([100000.0, 2000.0, 100000.0])

    expected = [  # (sat 1 battery after the slot, completed so far, sat 1 stored Gbit, sat 1 reward)
        (2000 - 500 - 400, 1, 3.0, 1 / 6),  # 1100 >= E_min
        (1100 - 500, 1, 3.0, 0.0),  # headroom 1100 - 1500 < 0: nothing sent
        (600 - 500, 1, 3.0, 0.0),
        (0 + 2000, 1, 3.0, 0.0),  # max(100 - 500, 0) + 100 s * 20 W
    ]
    for slot, (battery, completed, stored, reward) in enumerate(expected):
        td = advance(env, td, [HOLD, DOWN, HOLD])
        assert battery_j(env) == approx_j([100000 - 500 * (slot + 1), battery, 100000 - 500 * (slot + 1)])
        assert metric(td, "completed") == completed
        assert stored_gbit(env) == [0.0, stored, 0.0]
        assert rewards(env, td) == approx_r([0.0, reward, 0.0])


def test_sender_just_below_the_e_min_boundary_sends_nothing():
    """Headroom 400 J * (1 - 2e-8): one mission (400 J) would end the slot 8 microjoules below E_min.

    Regression: the send budget was rounded to float32, which sent the mission.
    """
    plan = tiny_plan(1, visible=[False, True, False], sgl_rate_mbps=50.0, sunlit_s=0.0)
    battery = 1900.0 - 400.0 * 2e-8
    env, td = tiny_env(
        plan, missions((2, 0, 1, 0)), ncs_battery_kj=4.0, initial_battery_fraction=battery / 4000
    )
    td = advance(env, td, [HOLD, DOWN, HOLD])
    assert metric(td, "completed") == 0
    assert battery_j(env)[1] == approx(battery - 500, rel=1e-12)
    assert battery_j(env)[1] >= 1000.0 - 500.0


def test_relay_out_of_receive_energy_rejects_the_rest():
    """Relay satellite 1 at 2000 J (E_min 1000): receive budget 2000 - 500 - 1000 = 500 J.

    ISL 50 Mbps: receiving 1 Gbit costs 1000/50*10 = 200 J, so 2 of the 4 offered missions are accepted.
    """
    plan = tiny_plan(1, isl=True, isl_rate_mbps=50.0, sunlit_s=0.0)
    env, td = tiny_env(plan, missions((4, 0, 0, 0)), ncs_battery_kj=4.0, initial_battery_fraction=0.5)
    td = advance(env, td, [ISL, ISL, HOLD])  # the empty relay's only action is the ISL back: it sends nothing
    assert stored_gbit(env) == [2.0, 2.0, 0.0]
    assert rewards(env, td) == approx_r([-2 / 6, 0.0, 0.0])
    # sat 0 (100 kJ): 100000 - 500 - 4000/50*20 (1600) = 97900; sat 1: 2000 - 500 - 400 = 1100
    assert battery_j(env) == approx_j([97900.0, 1100.0, 99500.0])


def test_mission_expires_after_its_survival_slots():
    """Survival 2 slots: a mission created at slot c can be sent in slots c and c + 1, then it is deleted.

    m1 (created 0) and m2 (1) never see a station and expire; m3 (2) is downlinked in its last slot, 3.
    Observation Rs~ (feature 3 of the own entity) = mean remaining slots / max survival (2).
    """
    plan = tiny_plan(
        4,
        visible=[[False] * 3, [False] * 3, [False] * 3, [False, True, False]],
        d1=TinyDomain("CM", survival_slots=2),
        d2=TinyDomain("OM", survival_slots=2),
    )
    env, td = tiny_env(plan, missions((1, 0, 1, 0), (1, 1, 1, 0), (1, 2, 1, 0)))
    rs = lambda: float(td["ncs", "observation"][0, 0, 3, 0])  # noqa: E731
    assert rs() == 1.0  # m1: 2 slots left
    expected = [  # (action of sat 1, held missions, expired, completed, generated, Rs~)
        (HOLD, [(1, 1, 0, 2), (1, 1, 0, 3)], 0, 0, 2, (1 + 2) / 2 / 2),
        (HOLD, [(1, 1, 0, 3), (1, 1, 0, 4)], 1, 0, 3, (1 + 2) / 2 / 2),  # m1 deleted at its deadline
        (HOLD, [(1, 1, 0, 4)], 2, 0, 3, 1 / 2),
        (DOWN, [], 2, 1, 3, 0.0),  # m3 downlinked in its last slot: completed, not expired
    ]
    for action, missions_left, expired, completed, generated, rs_value in expected:
        td = advance(env, td, [HOLD, action, HOLD])
        assert held(env) == missions_left
        assert (metric(td, "expired"), metric(td, "completed"), metric(td, "generated")) == (
            expired,
            completed,
            generated,
        )
        assert metric(td, "generated") == completed + expired + metric(td, "dropped") + metric(td, "stored")
        assert rs() == approx(rs_value)


def test_burst_mission_overtakes_common_ones():
    """Mode 2, SGL 10 Mbps: one 1-Gbit mission a slot from satellite 0's queue.

    Slot 1 queue: burst b (created 1), NM n (priority above CM, relayed from satellite 2), CM c1 (created 0),
    CM c2 (created 1). Serving order: burst, then priority, then least remaining survival, then oldest.
    """
    plan = tiny_plan(
        5,
        visible=[True, False, False],
        sgl_rate_mbps=10.0,
        idl=[True] + [False] * 4,
        d1=TinyDomain("CM"),
        d2=TinyDomain("NM"),
    )
    env, _ = tiny_env(plan, {"created": [], "origin": [], "cls": []}, mode="burst")
    cm, burst, nm = class_index(env, 0), class_index(env, 0, burst=True), class_index(env, 1)
    assert env.classes[nm].priority > env.classes[cm].priority
    env.script_missions([missions((2, 0, 0, cm), (1, 1, 0, cm), (1, 1, 0, burst), (1, 0, 2, nm))])
    td = env.reset()

    td = advance(env, td, [DOWN, HOLD, IDL])  # c0 (the only queue at slot 0 is c0, c1) and n moves to sat 0
    assert held(env) == sorted([(0, 0, cm, 10), (0, 0, cm, 11), (0, 0, burst, 4), (0, 2, nm, 10)])
    gone_in_order = [(0, 0, burst, 4), (0, 2, nm, 10), (0, 0, cm, 10), (0, 0, cm, 11)]
    for slot, mission in enumerate(gone_in_order, start=1):
        before = held(env)
        td = advance(env, td, [DOWN, HOLD, HOLD])
        assert sorted(set(before) - set(held(env))) == [mission] and len(held(env)) == len(before) - 1
        assert metric(td, "completed") == slot + 1
    assert metric(td, "completed_burst") == 1 and metric(td, "completed_common") == 4
    assert metric(td, "completed_matrix") == [[4, 1], [0, 0]]


def test_serving_order_least_remaining_survival_then_oldest():
    """Two CM domains (equal priority), D1 survival 3, D2 survival 4; SGL 10 Mbps: one mission a slot.

    Slot 1 queue at satellite 0: x2 (D1, created 0, deadline 3), m (D2, created 0, deadline 4, from
    satellite 2), y (D1, created 1, deadline 4): least remaining survival first (x2), then the older of equal
    deadlines (m). Downlinking m credits satellite 2, its origin, as well as satellite 0.

    The priority tie is what matters: equal-priority classes must not be ordered by class index
    (``missions.serving_rank`` gives every class its own rank, so D1's y goes before D2's older m).
    """
    plan = tiny_plan(
        4,
        visible=[True, False, False],
        sgl_rate_mbps=10.0,
        idl=[True] + [False] * 3,
        d1=TinyDomain("CM", survival_slots=3),
        d2=TinyDomain("CM", survival_slots=4),
    )
    env, td = tiny_env(plan, missions((2, 0, 0, 0), (1, 1, 0, 0), (1, 0, 2, 1)))
    td = advance(env, td, [DOWN, HOLD, IDL])
    assert held(env) == [(0, 0, 0, 3), (0, 0, 0, 4), (0, 2, 1, 4)]
    for mission, reward in (
        ((0, 0, 0, 3), [1 / 6, 0, 0]),
        ((0, 2, 1, 4), [1 / 6, 0, 1 / 6]),
        ((0, 0, 0, 4), [1 / 6, 0, 0]),
    ):
        before = held(env)
        td = advance(env, td, [DOWN, HOLD, HOLD])
        assert sorted(set(before) - set(held(env))) == [mission]
        assert rewards(env, td) == approx_r(reward)
    assert metric(td, "completed") == 4 and metric(td, "expired") == 0
    assert metric(td, "completed_by_origin") == [3, 1]


def test_new_missions_are_dropped_when_storage_is_full():
    """Satellite 1 (B_max 3 Gbit) downlinks one mission a slot (10 Mbps).

    Reset: 4 arrivals, 3 fit, 1 dropped. Slot 1 arrivals (Mode 2, 1 Gbit each): a common and a burst CM with
    1 Gbit free: collection follows the serving order, so the burst one is kept and the common one dropped.
    """
    plan = tiny_plan(2, visible=[False, True, False], sgl_rate_mbps=10.0)
    env, _ = tiny_env(plan, {"created": [], "origin": [], "cls": []}, mode="burst", ncs_storage_gbit=3.0)
    cm, burst = class_index(env, 0), class_index(env, 0, burst=True)
    env.script_missions([missions((4, 0, 1, cm), (1, 1, 1, cm), (1, 1, 1, burst))])
    td = env.reset()
    assert (metric(td, "generated"), metric(td, "dropped"), metric(td, "stored")) == (4, 1, 3)
    assert stored_gbit(env) == [0.0, 3.0, 0.0]

    td = advance(env, td, [HOLD, DOWN, HOLD])
    assert (
        metric(td, "generated"),
        metric(td, "dropped"),
        metric(td, "completed"),
        metric(td, "stored"),
    ) == (6, 2, 1, 3)
    assert (metric(td, "slot_generated"), metric(td, "slot_dropped")) == (2, 1)
    assert held(env) == [(1, 1, cm, 10)] * 2 + [(1, 1, burst, 4)]

    td = advance(env, td, [HOLD, DOWN, HOLD])  # the burst mission is served first
    assert held(env) == [(1, 1, cm, 10)] * 2
    assert metric(td, "completed_burst") == 1 and metric(td, "stored") == 2


@pytest.mark.parametrize("antennas", [1, None])
def test_station_antenna_limit_serves_the_highest_elevation(antennas):
    """Satellites 0 and 1 both see the only station (60 Mbps); elevations 30/60 deg in slot 0, 70/20 in 1.

    With one antenna only the higher satellite downlinks; the other keeps its missions and spends only E_o.
    """
    plan = tiny_plan(2, visible=[True, True, False], elevation_deg=[[30, 60, 0], [70, 20, 0]], sunlit_s=0.0)
    env, td = tiny_env(plan, missions((2, 0, 0, 0), (2, 0, 1, 0)), antennas_per_station=antennas)
    down_j = 2000 / 60 * 20  # 2 Gbit at 60 Mbps, 20 W

    td = advance(env, td, [DOWN, DOWN, HOLD])
    if antennas == 1:
        assert stored_gbit(env) == [2.0, 0.0, 0.0]
        assert rewards(env, td) == approx_r([0.0, 2 / 6, 0.0])
        assert battery_j(env) == approx_j([199500.0, 100000 - 500 - down_j, 199500.0])
    else:
        assert stored_gbit(env) == [0.0, 0.0, 0.0]
        assert rewards(env, td) == approx_r([2 / 6, 2 / 6, 0.0])
        assert battery_j(env) == approx_j([200000 - 500 - down_j, 100000 - 500 - down_j, 199500.0])

    td = advance(env, td, [DOWN, DOWN, HOLD])  # satellite 0 is now the higher one
    assert stored_gbit(env) == [0.0, 0.0, 0.0]
    assert metric(td, "completed") == 4
    if antennas == 1:
        assert rewards(env, td) == approx_r([2 / 6, 0.0, 0.0])
        assert battery_j(env) == approx_j([199000 - down_j, 99000 - down_j, 199000.0])


def test_relayed_missions_credit_their_origin_hierarchical():
    """HICMS structure. Slot 0: satellite 1 relays a 1-Gbit D1 mission over the ISL (BMS stage), satellite 2
    a 3-Gbit D2 mission over the IDL (TMS stage picks the auxiliary domain); both at 100 Mbps to satellite 0.
    Slot 1: satellite 0 downlinks both and its own new mission (1 + 1 + 3 = 5 <= 6 Gbit at 60 Mbps).
    Rewards: satellite 0 its 5 Gbit (its own mission once), satellites 1 and 2 the volume they originated.
    """
    plan = tiny_plan(
        2,
        visible=[[False] * 3, [True, False, False]],
        isl=[True, False],
        idl=[True, False],
        sunlit_s=0.0,
        d1=TinyDomain("CM", volume_gbit=1.0),
        d2=TinyDomain("OM", volume_gbit=3.0),
    )
    env, td = tiny_env(plan, missions((1, 0, 1, 0), (1, 0, 2, 1), (1, 1, 0, 0)), structure="hierarchical")
    # TMS masks (own domain, the auxiliary domain, hold): satellite 0 both, satellite 2 only the IDL
    assert td["cs", "tms_action_mask"][0].tolist() == [[True, True, False], [False, True, False]]
    assert td["cs", "action_mask"][0].tolist() == [
        [False, False, True, False, False, False],
        [False, False, False, False, False, True],
    ]

    td = advance(env, td, [ISL, ISL, IDL])  # satellite 0 is empty: its ISL offer to satellite 1 is nothing
    assert td["cs", "bms_active"][0, :, 0].tolist() == [True, False]
    assert held(env) == [(0, 0, 0, 11), (0, 1, 0, 10), (0, 2, 1, 10)]
    assert rewards(env, td) == approx_r([0.0, 0.0, 0.0])
    # sat 0: 200000 - 500 - (1000 + 3000)/100*10 (400 J received); sat 1: 100000 - 500 - 1000/100*20 (200)
    # sat 2: 200000 - 500 - 3000/100*20 (600)
    assert battery_j(env) == approx_j([199100.0, 99300.0, 198900.0])

    td = advance(env, td, [DOWN, HOLD, HOLD])
    assert held(env) == []
    assert rewards(env, td) == approx_r([5 / 6, 1 / 6, 3 / 6])
    assert td["cs", "tms_reward"][0, :, 0].tolist() == approx_r([5 / 6, 3 / 6])
    assert battery_j(env) == approx_j([199100 - 500 - 5000 / 60 * 20, 98800.0, 198400.0])
    assert metric(td, "completed_matrix") == [[2, 1], [0, 0]]
