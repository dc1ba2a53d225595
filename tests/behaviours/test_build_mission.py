import math

import pytest

from behaviours import BuildMission
from executive.pois import Poi
from executive.ports import PortError
from executive.telemetry import mavlink
from tests.fakes import FLAVOUR_PX4, Board, FakeVehicle, Status

POIS = [Poi(-30.0724, -51.1194), Poi(-30.0733, -51.1158, photo=True)]


def test_ardupilot_plan_keeps_home_slot_and_takeoff(board):
    board.put("pois", POIS)
    assert board.tick(BuildMission(altitude_m=40, hold_s=3, acceptance_radius_m=1.5)) == Status.SUCCESS
    plan = board.get("mission_plan")
    cmds = [i.command for i in plan.items]
    assert cmds == [mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_WAYPOINT,
                    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_DO_DIGICAM_CONTROL,
                    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH]
    assert plan.home_slot and plan.poi_seqs == (2, 3) and plan.end_seq == 5
    takeoff, wp = plan.items[1], plan.items[2]
    assert takeoff.z == 40 and takeoff.frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    assert (wp.x, wp.y, wp.param1, wp.param2) == (-300724000, -511194000, 3.0, 1.5)
    assert board.vehicle.sent == []


def test_px4_plan_has_no_home_slot_and_nan_yaw():
    board = Board(FakeVehicle(FLAVOUR_PX4))
    board.put("pois", POIS)
    assert board.tick(BuildMission(altitude_m=30, end="land")) == Status.SUCCESS
    plan = board.get("mission_plan")
    assert plan.items[0].command == mavlink.MAV_CMD_NAV_TAKEOFF and not plan.home_slot
    assert math.isnan(plan.items[1].param4)
    land = plan.items[-1]
    assert land.command == mavlink.MAV_CMD_NAV_LAND and (land.x, land.y) == (-300733000, -511158000)


def test_photo_everywhere_the_way_each_autopilot_takes_it(board):
    board.put("pois", POIS)
    board.tick(BuildMission(altitude_m=40, photo=True))
    items = board.get("mission_plan").items
    photos = [i for i in items if i.command == mavlink.MAV_CMD_DO_DIGICAM_CONTROL]
    assert len(photos) == 2 and all(p.x == 1 for p in photos)  # x: shoot (ArduPilot's mission trigger)
    assert not any(i.command == mavlink.MAV_CMD_IMAGE_START_CAPTURE for i in items)
    px4 = Board(FakeVehicle(FLAVOUR_PX4))
    px4.put("pois", POIS)
    px4.tick(BuildMission(altitude_m=40, photo=True))
    cmds = [i.command for i in px4.get("mission_plan").items]
    assert cmds.count(mavlink.MAV_CMD_IMAGE_START_CAPTURE) == 2


def test_parameters_ardupilot_does_not_keep_are_said_once(board, caplog):
    board.put("pois", POIS)
    with caplog.at_level("WARNING"):
        board.tick(BuildMission(altitude_m=40, acceptance_radius_m=1.5, hold_s=2.5))
    text = [r.getMessage() for r in caplog.records]
    assert len(text) == 2
    assert any("WPNAV_RADIUS" in t and "1.5" in t for t in text)
    assert any("whole seconds" in t and "2 s" in t for t in text)
    caplog.clear()
    with caplog.at_level("WARNING"):
        board.tick(BuildMission(altitude_m=40, hold_s=3))  # default radius 0: the autopilot's own
    assert not caplog.records


def test_no_pois_fails(board):
    board.put("pois", [])
    b = BuildMission(altitude_m=40)
    assert board.tick(b) == Status.FAILURE


def test_ports_are_checked():
    with pytest.raises(PortError):
        BuildMission(altitude_m=40, end="crash")
    with pytest.raises(PortError):
        BuildMission()
