"""PX4 1.17 SITL and rally points (issue 31, item 25): what it keeps of each form a rally point can be sent in,
what it reads back, and where its RTL (RTL_TYPE 0, its default: the closest of home and the rally points) goes.

Measured on this build (plain pymavlink, one rally point 328 m from home, 20 m above home or home's AMSL + 20):

| sent as | read back by MISSION_REQUEST_INT / MISSION_REQUEST | RTL |
|---|---|---|
| MISSION_ITEM_INT frame 3 | 6 / 3 | lands at the rally point (0.4 m) |
| MISSION_ITEM_INT frame 6 | 6 / 3 | "RTL: unsupported MAV_FRAME": flies off (1.5 km and going), or holds where it is |
| MISSION_ITEM_INT frame 0 | 5 / 0 | lands at the rally point (0.2 m) |
| MISSION_ITEM_INT frame 5 | 5 / 0 | "RTL: unsupported MAV_FRAME", flies off |
| MISSION_ITEM frame 0 | 5 / 0, x/y through a float32 (-300741997 for -300742000) | lands at it (0.9 m) |
| MISSION_ITEM frame 3 | 6 / 3, the same float32 position | (not flown) |

PX4 keeps the frame as sent, and its RTL reads only 0 and 3 (rtl.cpp setSafepointAsDestination); the read-back
says only whether the altitude is above home. So bt-exec sends frame 3 in MISSION_ITEM_INT, and uploads PX4's
rally list every time (executive.autopilots.storage, PX4.hidden_frames): one found on board may be in 6.
"""

from __future__ import annotations

import math
import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.mission.geodesy import distance_m
from tests.conftest import sim_url
from tests.sitl.conftest import HOME, GroundStation

M = mavutil.mavlink
RALLY, MISSION = M.MAV_MISSION_TYPE_RALLY, M.MAV_MISSION_TYPE_MISSION
pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]

WAYPOINT = (-30.0740, -51.1175)
RALLY_POINT = (-30.0742, -51.1175)  # 22 m past the waypoint, 328 m from home
INT, FLOAT = "MISSION_ITEM_INT", "MISSION_ITEM"
# (message, frame sent) -> (frame read back by MISSION_REQUEST_INT, by MISSION_REQUEST)
READ_BACK = {(INT, 3): (6, 3), (INT, 6): (6, 3), (INT, 0): (5, 0), (INT, 5): (5, 0), (FLOAT, 0): (5, 0),
             (FLOAT, 3): (6, 3)}


def _altitude(frame: int, home_alt_m: float) -> float:
    return 20.0 if frame in (3, 6) else home_alt_m + 20.0


def upload(g: GroundStation, items, mission_type: int, message: str = INT):
    """items: (frame, command, lat, lon, alt, params); each answered in ``message`` whatever PX4 asks with."""
    g.conn.mav.mission_count_send(*g.target, len(items), mission_type)
    while True:
        m = g.recv(("MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"), 5,
                   lambda m: getattr(m, "mission_type", 0) == mission_type)
        if m is None or m.get_type() == "MISSION_ACK":
            return None if m is None else m.type
        frame, cmd, lat, lon, alt, p = items[m.seq]
        if message == FLOAT:
            g.conn.mav.mission_item_send(*g.target, m.seq, frame, cmd, 0, 1, *p, lat, lon, alt, mission_type)
        else:
            g.conn.mav.mission_item_int_send(*g.target, m.seq, frame, cmd, 0, 1, *p, round(lat * 1e7),
                                             round(lon * 1e7), alt, mission_type)


def download(g: GroundStation, mission_type: int, message: str = INT) -> list:
    g.conn.mav.mission_request_list_send(*g.target, mission_type)
    count = g.recv("MISSION_COUNT", 5, lambda m: m.mission_type == mission_type)
    assert count is not None
    out = []
    for seq in range(count.count):
        if message == FLOAT:
            g.conn.mav.mission_request_send(*g.target, seq, mission_type)
        else:
            g.conn.mav.mission_request_int_send(*g.target, seq, mission_type)
        out.append(g.recv(message, 5, lambda m, s=seq: m.seq == s and m.mission_type == mission_type))
    g.conn.mav.mission_ack_send(*g.target, 0, mission_type)
    return out


def _home(g: GroundStation):
    g.request_stream(M.MAVLINK_MSG_ID_HOME_POSITION, 2)
    home = g.recv("HOME_POSITION", 30)
    assert home is not None, "no HOME_POSITION"
    return home.latitude / 1e7, home.longitude / 1e7, home.altitude / 1000.0


def _read_back_of_each_form(g: GroundStation) -> dict:
    home = _home(g)
    out = {}
    for message, frame in READ_BACK:
        rally = [(frame, M.MAV_CMD_NAV_RALLY_POINT, *RALLY_POINT, _altitude(frame, home[2]), (0, 0, 0, 0))]
        ack = upload(g, rally, RALLY, message)
        (as_int,), (as_float,) = download(g, RALLY, INT), download(g, RALLY, FLOAT)
        out[(message, frame)] = (ack, as_int.frame, as_float.frame, as_int.x, as_int.y, round(as_int.z - (
            0.0 if frame in (3, 6) else home[2]), 3))
    return out


def test_px4_keeps_a_rally_points_frame_but_reads_3_and_6_back_alike_and_the_simulator_does_too(px4, make_sim):
    real_gcs = GroundStation(px4.gcs_url)
    try:
        real = _read_back_of_each_form(real_gcs)
    finally:
        real_gcs.close()
    x, y = round(RALLY_POINT[0] * 1e7), round(RALLY_POINT[1] * 1e7)
    for (message, frame), (as_int, as_float) in READ_BACK.items():
        ack, got_int, got_float, got_x, got_y, alt = real[(message, frame)]
        assert (ack, got_int, got_float, alt) == (M.MAV_MISSION_ACCEPTED, as_int, as_float, 20.0), (message, frame)
        if message == INT:
            assert (got_x, got_y) == (x, y)
        else:  # a float MISSION_ITEM's degrees go through a float32: within 1e-6 degree (0.1 m)
            assert abs(got_x - x) + abs(got_y - y) < 10, (got_x, got_y)
    sim = make_sim(speedup=10, autopilot="px4", boot_s=1.0, gps_delay_s=2.0)
    sim_gcs = GroundStation(sim_url(sim))
    try:
        simulated = _read_back_of_each_form(sim_gcs)
    finally:
        sim_gcs.close()
    assert {k: v[:3] for k, v in simulated.items()} == {k: v[:3] for k, v in real.items()}


def _arm(g: GroundStation) -> None:
    for _ in range(40):  # PX4 refuses for its first seconds (TEMPORARILY_REJECTED)
        g.conn.mav.command_long_send(*g.target, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = g.recv("COMMAND_ACK", 2, lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM)
        if ack is not None and ack.result == M.MAV_RESULT_ACCEPTED:
            return
        time.sleep(0.5)
    raise AssertionError("PX4 did not arm")


def _position(g: GroundStation) -> tuple[float, float]:
    pos = g.latest.get("GLOBAL_POSITION_INT")
    return (math.nan, math.nan) if pos is None else (pos.lat / 1e7, pos.lon / 1e7)


def _wait_until(test, seconds: float) -> bool:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if test():
            return True
        time.sleep(0.2)
    return False


@pytest.mark.parametrize("frame", [0, 6])
def test_px4s_rtl_lands_at_a_rally_point_kept_in_frame_0_and_never_at_one_kept_in_6(px4, ground_station,
                                                                                           frame):
    """Frame 3 is flown through bt-exec in test_flights.py (the fenced mission's rally point). Frame 0, AMSL
    from home's altitude, lands there too; frame 6, what a client sending MISSION_ITEM_INT's own frame would
    pick, makes PX4's RTL say "RTL: unsupported MAV_FRAME" and never land at the rally point."""
    g = ground_station(px4)
    g.request_stream(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5)
    home = _home(g)
    rally = [(frame, M.MAV_CMD_NAV_RALLY_POINT, *RALLY_POINT, _altitude(frame, home[2]), (0, 0, 0, 0))]
    g.texts.clear()
    ack = upload(g, rally, RALLY)
    assert ack == M.MAV_MISSION_ACCEPTED, (ack, list(g.texts))
    nan = float("nan")
    mission = [(3, M.MAV_CMD_NAV_TAKEOFF, HOME[0], HOME[1], 25.0, (0, 0, 0, nan)),
               (3, M.MAV_CMD_NAV_WAYPOINT, *WAYPOINT, 25.0, (0, 0, 0, nan))]
    assert upload(g, mission, MISSION) == M.MAV_MISSION_ACCEPTED
    _arm(g)
    assert g.set_mode("MISSION") == M.MAV_RESULT_ACCEPTED
    assert _wait_until(lambda: distance_m(*_position(g), *WAYPOINT) < 5, 120), _position(g)
    # The texts are kept from the rally upload on: PX4 works out its RTL destination all along, not at the
    # command, so "RTL: unsupported MAV_FRAME" comes from before arming, and may stop before the RTL is asked.
    g.conn.mav.command_long_send(*g.target, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0, 0, 0)
    if frame == 0:
        disarmed = _wait_until(lambda: not g.latest["HEARTBEAT"].base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 120)
        assert disarmed and distance_m(*_position(g), *RALLY_POINT) < 3, (_position(g), list(g.texts))
        return
    # A frame-0 RTL from here is down at the rally point within about 8 wall seconds; 30 is far past it. What
    # frame 6 does then varies from run to run (flown off past 600 m, or held where it was with "RTL: start
    # return at -2147483648 m"): never the rally point.
    landed_there = _wait_until(lambda: not g.latest["HEARTBEAT"].base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
                               and distance_m(*_position(g), *RALLY_POINT) < 5, 30)
    texts = list(g.texts)
    g.set_mode("LAND")  # brought down where it got to
    assert not landed_there, (_position(g), texts)
    assert any(t.startswith("RTL: unsupported MAV_FRAME") for t in texts), texts
