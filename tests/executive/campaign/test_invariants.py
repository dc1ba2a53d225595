"""The campaign's rules on made-up flights: each rule broken once, and the same flight kept, passes."""

from __future__ import annotations

import json

from executive.campaign.invariants import check_flight
from executive.mavlink.mavutil_v2 import mavutil
from executive.mavlink.tlog import TelemetryLog

M = mavutil.mavlink
START = 1767225600.0
ARMED = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED
AUTO, LOITER, RTL, LAND = 3, 5, 6, 9  # ArduCopter's custom modes
PARAMETERS = {"battery_critical_pct": 10, "battery_low_pct": 25}
COMPLETED = {"result": "completed", "reason": "mission completed", "exit_code": 0, "pois_total": 0,
             "pois_reached": 0, "pois_done": [], "pois_unconfirmed": [], "emergencies": [], "landed_at": "home"}


class Flight:
    """A tlog written as the link writes one: the autopilot's messages and ours, each at its time."""

    def __init__(self, folder, name="flight", sysid=1):
        self.folder = folder
        self.tlog = TelemetryLog(folder / f"{name}.tlog")
        self.autopilot = M.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.us = M.MAVLink(None, srcSystem=1, srcComponent=M.MAV_COMP_ID_ONBOARD_COMPUTER)
        for m in (self.autopilot, self.us):
            m.WIRE_PROTOCOL_VERSION = "2.0"

    def put(self, t, side, msg):
        self.tlog.write(msg.pack(side), when=START + t)

    def heartbeat(self, t, mode, armed=True):
        self.put(t, self.autopilot, M.MAVLink_heartbeat_message(
            M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, ARMED if armed else 1, mode, 4, 3))

    def battery(self, t, pct):
        self.put(t, self.autopilot, M.MAVLink_sys_status_message(0, 0, 0, 500, 11000, 1500, pct, 0, 0, 0, 0, 0, 0))

    def mode(self, t, mode):
        self.put(t, self.us, M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, mode, 0, 0, 0, 0, 0))

    def landed(self, t):
        self.put(t, self.autopilot, M.MAVLink_extended_sys_state_message(0, M.MAV_LANDED_STATE_ON_GROUND))
        self.heartbeat(t, RTL, armed=False)

    def check(self, summary=None, code=0, log=True):
        self.tlog.close()
        if log:
            (self.folder / "flight.jsonl").write_text(json.dumps({"t": 0, "time": START, "tick": 0, "header": {
                "nodes": []}}) + "\n" + json.dumps({"t": 1, "time": START + 1, "tick": 1, "summary": {}}) + "\n")
        summary = summary or COMPLETED
        return [v.rule + ": " + v.detail for v in check_flight(self.folder, code, summary, None, PARAMETERS,
                                                               None).violations]


def _airborne(f):
    for t in range(0, 100, 1):
        f.heartbeat(t, AUTO)


def test_a_land_50_ms_after_the_critical_reading_is_kept_and_200_ms_is_not(tmp_path):
    for delay, broken in ((0.04, False), (0.2, True)):
        folder = tmp_path / str(delay)
        folder.mkdir()
        f = Flight(folder)
        _airborne(f)
        f.battery(100.0, 9)
        f.mode(100.0 + delay, LAND)
        f.landed(130)
        found = f.check()
        assert bool([v for v in found if v.startswith("critical_lands")]) == broken, found


def test_after_the_land_anything_else_commanded_is_a_violation(tmp_path):
    f = Flight(tmp_path)
    _airborne(f)
    f.battery(100.0, 9)
    f.mode(100.01, LAND)
    f.mode(101.0, RTL)
    f.landed(130)
    assert any("critical_lands: after LAND" in v and "DO_SET_MODE" in v for v in f.check())


def test_a_mode_nobody_asked_for_and_then_a_command_breaks_hands_off(tmp_path):
    f = Flight(tmp_path)
    _airborne(f)
    f.heartbeat(100, LOITER)  # the pilot
    f.heartbeat(101, LOITER)
    f.put(101.5, f.us, M.MAVLink_request_data_stream_message(1, 1, 0, 2, 1))  # telemetry: not a command
    f.mode(102, RTL)
    f.landed(140)
    found = f.check({**COMPLETED, "emergencies": ["pilot_override"], "result": "aborted", "exit_code": 1}, code=1)
    assert any(v.startswith("hands_off") and "LOITER" in v and "DO_SET_MODE" in v for v in found), found
    assert not any(v.startswith("exit_agrees") for v in found), found


def test_a_takeover_the_summary_does_not_report_and_a_wrong_exit_code(tmp_path):
    f = Flight(tmp_path)
    _airborne(f)
    f.heartbeat(100, LOITER)
    f.landed(140)
    found = f.check(code=1)
    assert any("exit code 1, the summary's 0" in v for v in found), found
    assert any("nobody asked for; the summary names no pilot_override" in v for v in found), found


def test_a_tlog_cut_short_and_a_flight_log_without_its_summary(tmp_path):
    f = Flight(tmp_path)
    _airborne(f)
    f.landed(140)
    f.tlog.close()
    data = (tmp_path / "flight.tlog").read_bytes()
    (tmp_path / "flight.tlog").write_bytes(data[:-7])
    (tmp_path / "flight.jsonl").write_text(json.dumps({"t": 0, "time": START, "tick": 0, "header": {}}) + "\n{\"t\"")
    found = f.check(log=False)
    assert any("tlog: the last record cut short" in v for v in found), found
    assert any("flight log: line 2 is no JSON" in v for v in found), found


def test_the_same_flight_kept_breaks_nothing(tmp_path):
    f = Flight(tmp_path)
    f.heartbeat(0, 4, armed=False)
    f.mode(1, AUTO)
    _airborne(f)
    f.landed(140)
    assert f.check() == []


def test_a_mission_start_resent_is_one_start_and_two_sent_are_two(tmp_path):
    def start(f, t, confirmation=0):
        f.put(t, f.us, M.MAVLink_command_long_message(1, 1, M.MAV_CMD_MISSION_START, confirmation, 0, 0, 0, 0, 0, 0,
                                                      0))

    def answer(f, t, result=M.MAV_RESULT_ACCEPTED):
        f.put(t, f.autopilot, M.MAVLink_command_ack_message(M.MAV_CMD_MISSION_START, result, 0, 0, 1,
                                                            M.MAV_COMP_ID_ONBOARD_COMPUTER))

    def flown(name, *steps):
        (tmp_path / name).mkdir()
        f = Flight(tmp_path / name)
        _airborne(f)
        for step in steps:
            step(f)
        f.landed(140)
        return [v for v in f.check() if v.startswith("one_arm_one_start")]

    # Campaign seed 11, flight 126: refused twice, then the third resent (its first ack late past the 1 s timeout),
    # and both its answers came: one start.
    assert flown("resent", lambda f: start(f, 10.0), lambda f: answer(f, 10.1, M.MAV_RESULT_TEMPORARILY_REJECTED),
                 lambda f: start(f, 10.7), lambda f: answer(f, 10.8, M.MAV_RESULT_TEMPORARILY_REJECTED),
                 lambda f: start(f, 11.3), lambda f: start(f, 12.3, confirmation=1), lambda f: answer(f, 12.4),
                 lambda f: answer(f, 14.0)) == []
    # Two MISSION_STARTs, each sent anew and accepted: two.
    assert flown("twice", lambda f: start(f, 10.0), lambda f: answer(f, 10.1), lambda f: start(f, 20.0),
                 lambda f: answer(f, 20.1)) == ["one_arm_one_start: 2 MISSION_STARTs accepted"]


def test_a_critical_reading_while_the_link_is_lost_counts_from_the_heartbeat_that_brings_it_back(tmp_path):
    # Campaign seed 12, flight 193: the first reading below critical came 0.25 s before the first HEARTBEAT after
    # a 7 s outage. Until that HEARTBEAT the link is lost (the autopilot's failsafe in charge), and the executive
    # commands nothing.
    for delay, broken in ((0.01, False), (0.2, True)):
        folder = tmp_path / str(delay)
        folder.mkdir()
        f = Flight(folder)
        for t in range(0, 93):
            f.heartbeat(t, AUTO)
        f.battery(96.75, 9)  # no HEARTBEAT since t=92: lost
        f.heartbeat(97.0, AUTO)
        f.mode(97.0 + delay, LAND)
        f.landed(130)
        found = [v for v in f.check() if v.startswith("critical_lands")]
        assert bool(found) == broken, found


def test_armed_again_after_a_disarm_on_the_ground_before_the_start_is_one_arm_and_a_third_is_not(tmp_path):
    from behaviours.start_mission import REARMS
    from executive.campaign import invariants
    assert invariants.REARMS == REARMS

    def flown(name, ground_disarms):
        (tmp_path / name).mkdir()
        f = Flight(tmp_path / name)
        f.heartbeat(0, 4, armed=False)
        t = 1.0
        for _ in range(ground_disarms):  # armed in GUIDED, on the ground; ArduCopter's DISARM_DELAY disarms it
            f.heartbeat(t, 4)
            f.put(t + 0.5, f.autopilot, M.MAVLink_extended_sys_state_message(0, M.MAV_LANDED_STATE_ON_GROUND))
            f.heartbeat(t + 10, AUTO, armed=False)
            t += 12
        f.put(t, f.us, M.MAVLink_command_long_message(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
        f.put(t + 1, f.autopilot, M.MAVLink_command_ack_message(M.MAV_CMD_MISSION_START, M.MAV_RESULT_ACCEPTED, 0, 0,
                                                                1, M.MAV_COMP_ID_ONBOARD_COMPUTER))
        for s in range(100):
            f.heartbeat(t + 1 + s, AUTO)
        f.landed(t + 140)
        return [v for v in f.check() if v.startswith("one_arm_one_start")]

    assert flown("once", 1) == [] and flown("twice", 2) == []
    assert flown("thrice", 3) == ["one_arm_one_start: the vehicle armed 4 times (3 disarmed on the ground before "
                                  "the start; armed again 2 times at most)"]


def test_an_arm_after_a_disarm_in_the_air_before_any_start_is_two_arms(tmp_path):
    f = Flight(tmp_path)
    f.heartbeat(0, 4, armed=False)
    f.heartbeat(1, 4)
    f.put(2, f.autopilot, M.MAVLink_extended_sys_state_message(0, M.MAV_LANDED_STATE_IN_AIR))
    f.heartbeat(3, 4, armed=False)
    for t in range(4, 100):
        f.heartbeat(t, AUTO)
    f.put(50, f.autopilot, M.MAVLink_extended_sys_state_message(0, M.MAV_LANDED_STATE_IN_AIR))
    f.landed(140)
    assert "one_arm_one_start: the vehicle armed 2 times" in f.check()


def test_the_autopilots_rtl_crossing_the_executives_own_is_no_takeover_and_later_is(tmp_path):
    # SITL campaign, seed 30 flight 4: ArduCopter's battery failsafe switched to RTL 1 ms before the executive's own
    # RTL for battery_low went out; the executive had not heard the switch yet.
    for delay, takeover in ((0.001, False), (0.5, True)):
        folder = tmp_path / str(delay)
        folder.mkdir()
        f = Flight(folder)
        _airborne(f)
        f.heartbeat(100, RTL)
        f.mode(100 + delay, RTL)
        f.landed(140)
        found = f.check({**COMPLETED, "emergencies": ["battery_low"], "result": "aborted", "exit_code": 1}, code=1)
        assert any(v.startswith("hands_off") for v in found) == takeover, (delay, found)
        assert any("nobody asked for" in v for v in found) == takeover, (delay, found)


def _px4_heartbeat(f, t, sub_mode, armed=True):
    f.put(t, f.autopilot, M.MAVLink_heartbeat_message(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4,
                                                      ARMED if armed else M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                                      4 << 16 | sub_mode << 24, 4, 3))


def test_a_px4_hold_out_of_its_rtl_is_a_takeover_and_its_missions_end_is_not(tmp_path):
    from executive.campaign.logs import read_tlog
    from executive.campaign.track import track_of
    loiter, mission, rtl = 3, 4, 5  # PX4's AUTO sub-modes
    for name, ends, takeover in (("rtl", rtl, (105.0, "LOITER")), ("mission", mission, None)):
        folder = tmp_path / name
        folder.mkdir()
        f = Flight(folder)
        for t in range(0, 100):
            _px4_heartbeat(f, t, mission)
        if ends == rtl:  # the executive's emergency RTL, then the pilot's hold
            f.put(100, f.us, M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 4, 5, 0, 0, 0, 0))
            for t in range(100, 105):
                _px4_heartbeat(f, t + 0.5, rtl)
        for t in range(105, 110):  # PX4's own hold at its mission's end, or the pilot's out of the RTL
            _px4_heartbeat(f, t, loiter)
        f.tlog.close()
        assert track_of(read_tlog(folder / "flight.tlog")).takeover == takeover, name
