import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import BuildMission
from executive.mission.types import Poi
from executive.schema.ports import PortError
from tests.fakes import Autopilot, Board, FakeVehicle, Status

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
    board = Board(FakeVehicle(Autopilot.PX4))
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
    px4 = Board(FakeVehicle(Autopilot.PX4))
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


def test_a_pois_own_altitude_and_hold_take_the_missions_place(board):
    board.put("pois", [Poi(-30.07, -51.11, alt=25.0, hold_s=4.0), Poi(-30.08, -51.12)])
    assert board.tick(BuildMission(altitude_m=40, hold_s=1)) == Status.SUCCESS
    wps = [board.get("mission_plan").items[s] for s in board.get("mission_plan").poi_seqs]
    assert [(w.z, w.param1) for w in wps] == [(25.0, 4.0), (40.0, 1.0)]


def _file_mission(home=True):
    from executive.mission.files.document import MissionDocument, SourceItem
    items = (SourceItem(22, 3, (0, 0, 0, 0, 0, 0, 20), where="m.txt:3"),
             SourceItem(16, 3, (0, 0, 0, 0, -30.07, -51.11, 20), where="m.txt:4"),
             SourceItem(115, 0, (90, 20, 1, 0, 0, 0, 0), where="m.txt:5"),
             SourceItem(16, 3, (0, 0, 0, 0, -30.08, -51.12, 20), where="m.txt:6"))
    home_row = SourceItem(16, 0, (0, 0, 0, 0, -30.0732, -51.1178, 12), where="m.txt:2") if home else None
    return MissionDocument(None, "wpl", (), items, home_row)


def test_a_mission_file_flies_as_it_is_with_ardupilots_home_slot(board):
    board.put("pois", [])
    board.put("file_mission", _file_mission())
    b = BuildMission(altitude_m=40)
    assert board.tick(b) == Status.SUCCESS
    plan = board.get("mission_plan")
    assert [i.command for i in plan.items] == [16, 22, 16, 115, 16]
    assert (plan.items[0].x, plan.items[0].z) == (-300732000, 12) and plan.home_slot
    assert plan.poi_seqs == (2, 4) and plan.end_seq == 4 and not plan.lands
    assert plan.items[3].param1 == 90 and plan.items[3].frame == 0
    assert "as they are" in b.feedback_message


def test_a_mission_file_on_px4_starts_at_seq_0():
    board = Board(FakeVehicle(Autopilot.PX4))
    board.put("pois", [])
    board.put("file_mission", _file_mission(home=False))
    assert board.tick(BuildMission(altitude_m=40)) == Status.SUCCESS
    plan = board.get("mission_plan")
    assert [i.command for i in plan.items] == [22, 16, 115, 16] and plan.poi_seqs == (1, 3)


def test_it_commands_nothing_and_needs_no_vehicle():
    """Issue 31: `bt-exec leaves` said BuildMission "commands the vehicle" (acts) though it sends nothing; which
    autopilot it builds for is the snapshot's HEARTBEAT.autopilot."""
    from behaviours import leaf_registry
    from executive.cli.leaves import describe
    assert BuildMission.acts is False
    assert describe(leaf_registry(), "BuildMission")["acts"] is False
    b = BuildMission(altitude_m=30)
    b.setup()  # no vehicle= : it needs none
    board = Board()
    board.put("pois", POIS)
    board.update(mav_autopilot=mavlink.MAV_AUTOPILOT_PX4)
    assert board.tick(b) == Status.SUCCESS and not board.get("mission_plan").home_slot
