import math

import pytest

from behaviours import BuildMission
from executive.pois import Poi
from executive.ports import PortError
from executive.telemetry import mavlink
from tests.fakes import FLAVOUR_PX4, FakeVehicle, Board, Status

POIS = [Poi(-30.0724, -51.1194), Poi(-30.0733, -51.1158, photo=True)]


def test_ardupilot_plan_keeps_home_slot_and_takeoff(board):
    board.put("pois", POIS)
    assert board.tick(BuildMission(altitude_m=40, hold_s=3, acceptance_radius_m=1.5)) == Status.SUCCESS
    plan = board.get("mission_plan")
    cmds = [i.command for i in plan.items]
    assert cmds == [mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_CMD_NAV_WAYPOINT,
                    mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_CMD_IMAGE_START_CAPTURE,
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


def test_photo_everywhere(board):
    board.put("pois", POIS)
    board.tick(BuildMission(altitude_m=40, photo=True))
    cmds = [i.command for i in board.get("mission_plan").items]
    assert cmds.count(mavlink.MAV_CMD_IMAGE_START_CAPTURE) == 2


def test_no_pois_fails(board):
    board.put("pois", [])
    b = BuildMission(altitude_m=40)
    assert board.tick(b) == Status.FAILURE


def test_ports_are_checked():
    with pytest.raises(PortError):
        BuildMission(altitude_m=40, end="crash")
    with pytest.raises(PortError):
        BuildMission()
