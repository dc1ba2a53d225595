from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import LinkLost
from tests.fakes import Status, flying


def test_up_is_failure(board):
    board.set(flying())
    assert board.tick(LinkLost()) == Status.FAILURE
    assert board.vehicle.sent == []


def test_lost_holds_then_resynchronises(board):
    b = LinkLost(resync_timeout_s=5)
    board.set(flying(time=0))
    board.tick(b)
    board.set(flying(link_ok=False, time=1))
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == []  # the autopilot's failsafe is in charge
    board.set(flying(link_ok=True, heartbeats=20, time=9, mission_current_time=3.0))
    assert board.tick(b) == Status.RUNNING  # telemetry older than the return: not in step yet
    assert board.vehicle.sent == [("request_message", mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)]
    board.set(flying(link_ok=True, heartbeats=21, time=9.5, mission_current_time=9.4))
    assert board.tick(b) == Status.FAILURE
    assert board.get("emergency") == ()


def test_resync_gives_up_waiting_for_mission_current(board):
    b = LinkLost(resync_timeout_s=2)
    board.set(flying(link_ok=False, time=0))
    board.tick(b)
    board.set(flying(time=1, heartbeats=30, mission_current_time=None))
    assert board.tick(b) == Status.RUNNING
    board.set(flying(time=3.5, heartbeats=31, mission_current_time=None))
    assert board.tick(b) == Status.FAILURE


def test_lost_for_good_latches(board):
    b = LinkLost(link_lost_exit_s=30)
    board.set(flying(link_ok=False, time=0))
    board.tick(b)
    board.set(flying(link_ok=False, time=31))
    assert board.tick(b) == Status.SUCCESS
    assert board.get("emergency") == ("link_lost",)
