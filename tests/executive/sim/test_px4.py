"""The simulator's PX4 personality (``--autopilot px4``) with a plain pymavlink ground station.

What it does is PX4 SITL's (held to it by tests/sitl/test_differential.py); these
run without SITL, and cover what the differential test cannot reach (arming
before readiness, the battery floor).
"""

import time

from tests.executive.sim.client import M


def _px4(make_sim, **kw):
    kw.setdefault("boot_s", 0.5)
    kw.setdefault("prearm_s", 0.5)  # PX4's arming refusal window (4 s on SITL)
    kw.setdefault("gps_delay_s", 0.5)
    return make_sim(autopilot="px4", **kw)


def _mode_acks(gcs, main, sub, window=0.5):
    gcs.conn.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, main, sub, 0, 0, 0, 0)
    acks, end = [], time.monotonic() + window
    while time.monotonic() < end:
        m = gcs.wait("COMMAND_ACK", end - time.monotonic(), lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
        if m is not None:
            acks.append(m.result)
    return acks


def test_heartbeat_and_modes_as_px4(make_sim, gcs_for):
    sim = _px4(make_sim)
    gcs = gcs_for(sim)
    hb = gcs.wait_standby()
    assert (hb.autopilot, hb.type, hb.base_mode, hb.custom_mode) == (M.MAV_AUTOPILOT_PX4, M.MAV_TYPE_QUADROTOR, 29,
                                                                      4 << 16 | 3 << 24)  # AUTO.LOITER
    assert _mode_acks(gcs, 4, 4) == [0, 0]  # AUTO.MISSION: ACCEPTED, then ACCEPTED
    assert gcs.wait("HEARTBEAT", 3, lambda m: m.custom_mode == 4 << 16 | 4 << 24) is not None
    assert _mode_acks(gcs, 3, 0) == [0, 1]  # POSCTL without an RC: ACCEPTED, then TEMPORARILY_REJECTED
    gcs.wait("STATUSTEXT", 0.5)
    assert any("Switching to Position is currently not available" in m.text for m in gcs.seen
               if m.get_type() == "STATUSTEXT")


def test_arming_is_refused_at_first_with_px4s_text_in_two_chunks(make_sim, gcs_for):
    sim = _px4(make_sim, prearm_s=4.0)
    gcs = gcs_for(sim)
    gcs.wait_standby()
    while sim.model.t < 3.0:
        time.sleep(0.05)
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_TEMPORARILY_REJECTED
    texts = [m for m in gcs.seen if m.get_type() == "STATUSTEXT"]
    assert [t.text for t in texts[-2:]] == ["Arming denied: Resolve system health failures firs", "t"]
    assert texts[-1].id == texts[-2].id != 0 and [t.chunk_seq for t in texts[-2:]] == [0, 1]
    while sim.model.t < 4.2:
        time.sleep(0.05)
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED


def test_no_home_slot_and_items_kept_as_float32(make_sim, gcs_for):
    sim = _px4(make_sim)
    gcs = gcs_for(sim)
    gcs.wait_standby()
    items = [(22, 3, 0, -30.072, -51.12, 10.0), (16, 3, 2.5, -30.0721, -51.1201, 25.123),
             (20, 2, 0, 0, 0, 0.0)]
    assert gcs.upload(items) == M.MAV_MISSION_ACCEPTED
    assert {m.get_type() for m in gcs.seen if m.get_type().startswith("MISSION_REQUEST")} == {"MISSION_REQUEST_INT"}
    back = gcs.download()
    assert [(m.command, m.frame) for m in back] == [(22, 6), (16, 6), (20, 2)]  # seq 0 is the take-off
    assert back[1].param1 == 2.5 and abs(back[1].z - 25.123) < 1e-5


def test_a_mission_ends_in_rtl_and_the_reached_items_come_as_px4_reports_them(make_sim, gcs_for):
    sim = _px4(make_sim, speedup=20, cruise_mps=5.0)
    gcs = gcs_for(sim)
    gcs.wait_standby()
    lat, lon = -30.0720, -51.1200
    items = [(22, 3, 0, lat, lon, 10.0), (16, 3, 0, lat + 0.0002, lon, 10.0), (203, 2, 0, 0, 0, 0.0),
             (16, 3, 0, lat, lon + 0.0002, 10.0), (20, 2, 0, 0, 0, 0.0)]
    assert gcs.upload(items) == M.MAV_MISSION_ACCEPTED
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert _mode_acks(gcs, 4, 4, window=0.2) == [0, 0]  # PX4 flies the mission as soon as it is in MISSION
    assert gcs.wait("HEARTBEAT", 60, lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED) is not None
    reached = [m.seq for m in gcs.seen if m.get_type() == "MISSION_ITEM_REACHED"]
    assert sorted(set(reached)) == [0, 2, 4]  # waypoint 1 as its DO item's seq 2, waypoint 3 as the RTL's 4
    assert reached.count(0) >= 3  # each sent again, about once a (simulated) second
    current = [m.seq for m in gcs.seen if m.get_type() == "MISSION_CURRENT"]
    assert 2 not in current  # a DO item is never current
    modes = [m.custom_mode for m in gcs.seen if m.get_type() == "HEARTBEAT" and m.base_mode & 128]
    assert modes[0] == 4 << 16 | 4 << 24 and modes[-1] == 4 << 16 | 5 << 24  # AUTO.MISSION, then AUTO.RTL
    states = [m.mission_state for m in gcs.seen if m.get_type() == "MISSION_CURRENT"]
    assert states[-1] == 5  # complete
    assert abs(sim.model.lat - lat) < 1e-5 and abs(sim.model.lon - lon) < 1e-5  # home


def test_without_a_return_it_holds_in_loiter(make_sim, gcs_for):
    sim = _px4(make_sim, speedup=20)
    gcs = gcs_for(sim)
    gcs.wait_standby()
    lat, lon = -30.0720, -51.1200
    assert gcs.upload([(22, 3, 0, lat, lon, 10.0), (16, 3, 0, lat + 0.0002, lon, 10.0)]) == M.MAV_MISSION_ACCEPTED
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    _mode_acks(gcs, 4, 4, window=0.2)
    hb = gcs.wait("HEARTBEAT", 30, lambda m: m.custom_mode == 4 << 16 | 3 << 24 and m.base_mode & 128)
    assert hb is not None  # AUTO.LOITER, armed, hovering at the last item
    time.sleep(0.5)
    assert sim.model.armed and sim.model.flying


def test_its_battery_drains_to_the_floor_while_armed(make_sim, gcs_for):
    sim = _px4(make_sim, speedup=20, params={"SIM_BAT_MIN_PCT": 20.0})
    gcs = gcs_for(sim)
    gcs.wait_standby()
    assert gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    _mode_acks(gcs, 4, 2, window=0.2)  # AUTO.TAKEOFF, so it does not disarm idle
    status = gcs.wait("SYS_STATUS", 10, lambda m: m.battery_remaining <= 20)
    assert status is not None and status.battery_remaining == 20 and abs(status.voltage_battery - 14760) < 20
