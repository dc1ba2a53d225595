from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import EndMission
from executive.mavlink.mission_items import MissionItem
from executive.mission.types import MissionPlan
from tests.fakes import ACCEPTED, Autopilot, Board, FakeVehicle, Status, flying

ITEMS = (MissionItem(16), MissionItem(22), MissionItem(16), MissionItem(16))


def test_a_plan_that_lands_needs_nothing(board):
    board.put("mission_plan", MissionPlan(ITEMS, (2, 3), 3, True, lands=True))
    assert board.tick(EndMission()) == Status.SUCCESS and board.vehicle.sent == []


def test_after_the_last_item_it_returns_as_end_says(board):
    board.put("mission_plan", MissionPlan(ITEMS, (2, 3), 3, True, lands=False))
    board.set(flying(mission_current_seq=3))
    b = EndMission(end="rtl")
    assert board.tick(b) == Status.RUNNING and board.vehicle.sent == []  # still flying to it
    board.set(flying(mission_current_seq=3, mission_reached=(2, 3)))
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.last.name == "set_mode" and board.vehicle.last.args == ("RTL",)
    board.vehicle.last.finish(ACCEPTED)
    board.set(flying(mode="RTL", mission_current_seq=3, mission_reached=(2, 3)))
    assert board.tick(b) == Status.SUCCESS


def test_px4_mission_complete_state_counts_as_done():
    board = Board(FakeVehicle(Autopilot.PX4))
    board.put("mission_plan", MissionPlan(ITEMS[1:], (1, 2), 2, False, lands=False))
    board.set(flying(mode="LOITER", mav_autopilot=mavlink.MAV_AUTOPILOT_PX4, mission_current_seq=2, mission_state=5))
    b = EndMission(end="land")
    assert board.tick(b) == Status.RUNNING and board.vehicle.last.args == ("LAND",)


def test_a_pilot_in_control_ends_it(board):
    board.put("mission_plan", MissionPlan(ITEMS, (2, 3), 3, True, lands=False))
    board.vehicle.relinquish("pilot")
    board.set(flying(mission_current_seq=3, mission_reached=(3,)))
    b = EndMission()
    board.tick(b)
    assert board.tick(b) == Status.FAILURE and "not in control" in b.feedback_message
