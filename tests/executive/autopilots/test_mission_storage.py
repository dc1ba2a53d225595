"""The read-back comparison knows what each autopilot keeps, and still catches a wrong mission."""

import math
import struct

import pytest

from executive.autopilots.ardupilot import STORAGE as ARDUPILOT
from executive.autopilots.px4 import STORAGE as PX4
from executive.autopilots.registry import flavour_for
from executive.autopilots.storage import STRICT, compare_readback, ignored_fields, stored_form
from executive.mavlink.mavutil_v2 import mavutil
from executive.mavlink.mission_items import MissionItem

M = mavutil.mavlink
LAT, LON = -300722000, -511200000

# Sent -> read back, measured on ArduCopter 4.1 SITL (../shared/ardupilot-sitl) with a pymavlink client:
# (command, frame, params, x, y, z) both sides. tests/sitl/test_differential.py measures them again live.
ARDUCOPTER_MEASURED = [
    ((22, 6, (15, 0, 0, 33), LAT, LON, 30.123), (22, 3, (15, 0, 0, 0), LAT, LON, 30.12)),
    ((16, 6, (2.5, 2.7, 0.5, 45), LAT + 1000, LON + 1000, 30.129),
     (16, 3, (2, 0, 0, 0), LAT + 1000, LON + 1000, 30.12)),
    ((16, 3, (2.9, 0, 0, 0), LAT + 2000, LON + 1000, 40.0), (16, 3, (2, 0, 0, 0), LAT + 2000, LON + 1000, 40.0)),
    ((16, 0, (0, 0, 0, 0), LAT, LON, 50.0), (16, 0, (0, 0, 0, 0), LAT, LON, 50.0)),
    ((16, 10, (0, 0, 0, 0), LAT, LON, 50.0), (16, 10, (0, 0, 0, 0), LAT, LON, 50.0)),
    ((19, 3, (3.3, 0, 3.3, 1), LAT, LON, 20), (19, 3, (3, 0, 1, 1), LAT, LON, 20)),
    ((17, 3, (0, 0, 5, 0), LAT, LON, 20), (17, 3, (0, 0, 5, 0), LAT, LON, 20)),
    ((18, 3, (2, 0, 7, 0), LAT, LON, 20), (18, 3, (2, 0, 7, 0), LAT, LON, 20)),
    ((82, 3, (4.7, 0, 0, 0), LAT, LON, 20), (82, 3, (4, 0, 0, 0), LAT, LON, 20)),
    ((21, 3, (0, 0, 0, 0), LAT, LON, 0), (21, 3, (0, 0, 0, 1), LAT, LON, 0)),
    ((21, 6, (0, 0, 0, 0), 0, 0, 0), (21, 3, (0, 0, 0, 1), 0, 0, 0)),
    ((20, 3, (0, 0, 0, 0), 0, 0, 0), (20, 0, (0, 0, 0, 0), 0, 0, 0)),
    ((20, 2, (0, 0, 0, 0), 0, 0, 0), (20, 0, (0, 0, 0, 0), 0, 0, 0)),
    ((20, 6, (0, 0, 0, 0), 0, 0, 0), (20, 0, (0, 0, 0, 0), 0, 0, 0)),
    ((93, 2, (5.5, -1, -1, -1), 0, 0, 0), (93, 0, (5.5, -1, -1, -1), 0, 0, 0)),
    ((112, 2, (5.5, 0, 0, 0), 0, 0, 0), (112, 0, (5.5, 0, 0, 0), 0, 0, 0)),
    ((114, 2, (12.3, 0, 0, 0), 0, 0, 0), (114, 0, (12.300000190734863, 0, 0, 0), 0, 0, 0)),
    ((115, 2, (90, 10, 1, 0), 0, 0, 0), (115, 0, (90, 10, 1, 0), 0, 0, 0)),
    ((178, 2, (1, 5.5, -1, 0), 0, 0, 0), (178, 0, (1, 5.5, -1, 0), 0, 0, 0)),
    ((181, 2, (0, 1, 0, 0), 0, 0, 0), (181, 0, (0, 1, 0, 0), 0, 0, 0)),
    ((183, 2, (9, 1500, 0, 0), 0, 0, 0), (183, 0, (9, 1500, 0, 0), 0, 0, 0)),
    ((184, 2, (9, 1500, 3, 1.5), 0, 0, 0), (184, 0, (9, 1500, 3, 1.5), 0, 0, 0)),
    ((189, 2, (0, 0, 0, 0), LAT, LON, 0), (189, 0, (0, 0, 0, 0), LAT, LON, 0)),
    ((201, 3, (0, 0, 0, 0), LAT, LON, 10), (201, 3, (0, 0, 0, 0), LAT, LON, 10)),
    ((203, 2, (0, 0, 0, 0), 1, 0, 0), (203, 0, (0, 0, 0, 0), 1, 0, 0)),
    ((202, 2, (1, 2, 3, 4), 0, 0, 0), (202, 0, (1, 2, 3, 4), 0, 0, 0)),
    ((205, 2, (10, 20, 30, 0), 0, 0, 0), (205, 0, (10, 20, 30, 0), 0, 0, 0)),
    ((206, 2, (25, 0, 0, 0), 0, 0, 0), (206, 0, (25, 0, 0, 0), 0, 0, 0)),
    ((206, 2, (12, 0, 1, 0), 0, 0, 0), (206, 0, (12, 0, 1, 0), 0, 0, 0)),  # trigger at once: kept (a survey's)
    ((207, 2, (1, 0, 0, 0), 0, 0, 0), (207, 0, (1, 0, 0, 0), 0, 0, 0)),
    ((211, 2, (1, 1, 0, 0), 0, 0, 0), (211, 0, (1, 1, 0, 0), 0, 0, 0)),
    ((212, 2, (1, 0, 0, 0), 0, 0, 0), (212, 0, (1, 0, 0, 0), 0, 0, 0)),
    ((222, 2, (5, 10, 100, 200), 0, 0, 0), (222, 0, (5, 10, 100, 200), 0, 0, 0)),
    ((92, 2, (1, 0, 0, 0), 0, 0, 0), (92, 0, (1, 0, 0, 0), 0, 0, 0)),
    ((94, 2, (5, 0, 0, 0), LAT, LON, 0), (94, 0, (5, 0, 0, 0), LAT, LON, 0)),
    ((30, 3, (1, 0, 0, 0), 0, 0, 35), (30, 3, (1, 0, 0, 0), 0, 0, 35)),
    ((31, 3, (0, 7, 0, 1), LAT, LON, 20), (31, 3, (0, 7, 0, 1), LAT, LON, 20)),
    ((179, 2, (1, 0, 0, 0), LAT, LON, 10), (179, 0, (1, 0, 0, 0), LAT, LON, 10)),
    ((42600, 2, (1, 1, 2.5, 1.5), 0, 0, 0), (42600, 0, (1, 1, 2.5, 1.5), 0, 0, 0)),
]


def item(cmd, frame, params, x, y, z):
    return MissionItem(cmd, frame, *map(float, params), x, y, float(z))


HOME = item(16, 0, (0, 0, 0, 0), 0, 0, 0)


@pytest.mark.parametrize("sent,got", ARDUCOPTER_MEASURED,
                         ids=[str(s[0]) + "/" + str(s[1]) for s, _ in ARDUCOPTER_MEASURED])
def test_what_arducopter_kept_reads_back_equal(sent, got):
    assert compare_readback([HOME, item(*sent)], [HOME, item(*got)], ARDUPILOT) is None


def test_the_flagship_rtl_item_reads_back_equal():
    # The failure first seen on SITL: RTL sent in frame 3 comes back in frame 0.
    sent = MissionItem(M.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
    got = MissionItem(M.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=M.MAV_FRAME_GLOBAL)
    assert compare_readback([HOME, sent], [HOME, got], ARDUPILOT) is None
    # Strictly compared, it is a difference, named field by field.
    m = compare_readback([HOME, sent], [HOME, got], STRICT)
    assert str(m) == "item 1 (NAV_RETURN_TO_LAUNCH): frame sent 3 (GLOBAL_RELATIVE_ALT), stored 0 (GLOBAL)"


WP = item(16, 6, (2.5, 0, 0, 0), LAT, LON, 40.0)


@pytest.mark.parametrize("change,field", [
    (dict(command=M.MAV_CMD_NAV_LOITER_UNLIM), "command"),
    (dict(x=LAT + 1), "latitude (degE7)"),
    (dict(y=LON - 1), "longitude (degE7)"),
    (dict(z=40.02), "altitude"),
    (dict(z=39.98), "altitude"),
    (dict(param1=3.0), "param1"),
    (dict(frame=M.MAV_FRAME_GLOBAL), "frame"),
    (dict(frame=M.MAV_FRAME_GLOBAL_TERRAIN_ALT), "frame"),
])
def test_what_arducopter_does_keep_must_still_match(change, field):
    from dataclasses import replace
    got = replace(stored_form(WP, ARDUPILOT), **change)
    m = compare_readback([HOME, WP], [HOME, got], ARDUPILOT)
    assert m is not None and m.field == field and m.seq == 1, m
    assert str(m).startswith("item 1 (NAV_WAYPOINT): ")


def test_altitude_within_a_centimetre_and_hold_in_whole_seconds_pass():
    got = item(16, 3, (2, 0, 0, 0), LAT, LON, 39.995)
    assert compare_readback([HOME, WP], [HOME, got], ARDUPILOT) is None


def test_a_wrong_jump_target_fails():
    jump = item(177, 2, (3, 2, 0, 0), 0, 0, 0)
    got = item(177, 0, (4, 2, 0, 0), 0, 0, 0)
    m = compare_readback([HOME, jump], [HOME, got], ARDUPILOT)
    assert str(m) == "item 1 (DO_JUMP): param1 sent 3, stored 4"


def test_missing_and_extra_items_fail():
    assert str(compare_readback([HOME, WP, WP], [HOME, WP], ARDUPILOT)) == "autopilot holds 2 items, 3 were sent"
    assert compare_readback([HOME, WP], [HOME, WP, WP], ARDUPILOT) is not None


def test_seq_0_home_is_not_compared_on_ardupilot_but_is_elsewhere():
    home_before = item(16, 0, (0, 0, 0, 0), 0, 0, 0)  # before a home exists it reads 0/0
    assert compare_readback([item(16, 0, (0, 0, 0, 0), LAT, LON, 0), WP],
                            [home_before, stored_form(WP, ARDUPILOT)], ARDUPILOT) is None
    assert compare_readback([WP], [item(16, 6, (2.5, 0, 0, 0), LAT + 5, LON, 40.0)], PX4) is not None


def test_unknown_commands_compare_strictly():
    odd = item(31000, 2, (1.5, 0, 0, 0), 0, 0, 0)  # MAV_CMD_WAYPOINT_USER_1: not in the table
    assert compare_readback([HOME, odd], [HOME, odd], ARDUPILOT) is None
    m = compare_readback([HOME, odd], [HOME, item(31000, 2, (1, 0, 0, 0), 0, 0, 0)], ARDUPILOT)
    assert m is not None and m.field == "param1"


def test_px4_reports_frame_3_as_6_and_keeps_floats():
    sent = item(16, 3, (2.5, 2.7, 0, 45), LAT, LON, 25.123)
    got = item(16, 6, (2.5, 2.7, 0, 45), LAT, LON, 25.123)
    assert compare_readback([sent], [got], PX4) is None
    rounded = item(16, 6, (2, 0, 0, 0), LAT, LON, 25.12)
    assert compare_readback([sent], [rounded], PX4) is not None  # PX4 would have kept them


def test_the_message_says_what_the_autopilot_should_have_kept():
    got = item(16, 3, (3, 0, 0, 0), LAT, LON, 40.0)
    sent = item(16, 6, (2.5, 0, 0, 0), LAT, LON, 40.0)
    assert str(compare_readback([HOME, sent], [HOME, got], ARDUPILOT)) == \
        "item 1 (NAV_WAYPOINT): param1 sent 2.5, stored 3 (the autopilot keeps 2)"


def test_ignored_fields_name_what_ardupilot_drops():
    wp = item(16, 6, (5, 1.5, 0, 0), LAT, LON, 40.0)
    assert ignored_fields(wp, ARDUPILOT) == ["param2"]
    assert ignored_fields(item(16, 6, (2.5, 0, 0, 0), LAT, LON, 40.0), ARDUPILOT) == ["param1"]
    assert ignored_fields(wp, PX4) == []
    assert ignored_fields(item(16, 6, (0, 0, 0, math.nan), LAT, LON, 40.0), ARDUPILOT) == []


def test_storage_by_flavour():
    assert flavour_for("ardupilot").storage is ARDUPILOT and flavour_for("px4").storage is PX4
    assert flavour_for(None).storage is STRICT and flavour_for("other").storage is STRICT


# -- mission_type FENCE and RALLY, as read back from the SITLs (tests/sitl: the same items, uploaded and read) -----
def _fence_and_rally():
    from executive.mission.fence import FenceShape, Geofence, RallyPoint
    lat, lon, d = -30.0722, -51.1200, 0.001
    return Geofence((
        FenceShape(True, ((lat - d, lon - d), (lat + d, lon - d), (lat + d, lon + d), (lat - d, lon + d))),
        FenceShape(False, ((lat + 0.0003, lon + 0.0003), (lat + 0.0005, lon + 0.0003), (lat + 0.0004, lon + 0.0006))),
        FenceShape(True, center=(lat, lon), radius_m=150.37),
        FenceShape(False, center=(lat - 0.0005, lon - 0.0005), radius_m=20.55)),
        rally=(RallyPoint(lat + 0.0004, lon - 0.0004, 25.37), RallyPoint(lat - 0.0004, lon + 0.0004, 31.005)))


def test_fence_and_rally_read_back_as_each_sitl_keeps_them():
    fence = _fence_and_rally()
    sent_fence, sent_rally = fence.fence_items(), fence.rally_items()
    # ArduCopter 4.1 SITL: frame 0, the vertex count and radius whole, a rally altitude in whole metres, frame 3.
    ap_fence = [MissionItem(i.command, 0, float(int(i.param1)), 0, 0, 0, i.x, i.y, 0.0, 0, 0, i.mission_type)
                for i in sent_fence]
    ap_rally = [MissionItem(i.command, 3, 0, 0, 0, 0, i.x, i.y, float(int(i.z)), 0, 0, i.mission_type)
                for i in sent_rally]
    assert [i.param1 for i in ap_fence][-2:] == [150.0, 20.0] and [i.z for i in ap_rally] == [25.0, 31.0]
    assert compare_readback(sent_fence, ap_fence, ARDUPILOT) is None
    assert compare_readback(sent_rally, ap_rally, ARDUPILOT) is None
    # PX4 1.17 SITL: float32 kept, the fence in frame 5 as sent, a rally point's frame 6; seq 0 current.
    f32 = lambda v: struct.unpack("<f", struct.pack("<f", v))[0]  # noqa: E731
    px4_fence = [MissionItem(i.command, 5, f32(i.param1), 0, 0, 0, i.x, i.y, 0.0, int(n == 0), 0, i.mission_type)
                 for n, i in enumerate(sent_fence)]
    px4_rally = [MissionItem(i.command, 6, 0, 0, 0, 0, i.x, i.y, f32(i.z), int(n == 0), 1, i.mission_type)
                 for n, i in enumerate(sent_rally)]
    assert compare_readback(sent_fence, px4_fence, PX4) is None
    assert compare_readback(sent_rally, px4_rally, PX4) is None
    # A radius that came back otherwise is a difference, named.
    wrong = list(px4_fence)
    wrong[7] = MissionItem(wrong[7].command, 5, 15.0, 0, 0, 0, wrong[7].x, wrong[7].y, 0.0, 0, 0, 1)
    assert "item 7 (NAV_FENCE_CIRCLE_INCLUSION): param1 sent 150.37, stored 15" in str(
        compare_readback(sent_fence, wrong, PX4))
