from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import LinkLost, LinkResync
from tests.fakes import Status, flying


def test_up_is_failure(board):
    board.set(flying())
    assert board.tick(LinkLost()) == Status.FAILURE
    assert board.vehicle.sent == []


def test_lost_holds_and_back_lets_the_tree_on_at_once(board):
    b = LinkLost()
    board.set(flying(time=0))
    board.tick(b)
    board.set(flying(link_ok=False, time=1))
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == []  # the autopilot's failsafe is in charge
    board.set(flying(link_ok=True, heartbeats=20, time=9, link_outages=1))
    assert board.tick(b) == Status.FAILURE  # the other emergencies judge what came back; LinkResync the rest
    assert board.vehicle.sent == [] and board.get("emergency") == ()


def test_lost_for_good_latches(board):
    b = LinkLost(link_lost_exit_s=30)
    board.set(flying(link_ok=False, time=0))
    board.tick(b)
    board.set(flying(link_ok=False, time=31))
    assert board.tick(b) == Status.SUCCESS
    assert board.get("emergency") == ("link_lost",)


def test_resync_holds_after_an_outage_until_heartbeat_and_mission_current_are_newer(board):
    b = LinkResync(resync_timeout_s=5)
    board.set(flying(time=0, heartbeats=10))
    assert board.tick(b) == Status.FAILURE and board.vehicle.sent == []  # no outage yet
    board.set(flying(link_ok=True, heartbeats=20, time=9, mission_current_time=3.0, link_outages=1))
    assert board.tick(b) == Status.RUNNING  # telemetry older than the return: not in step yet
    assert board.vehicle.sent == [("request_message", mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)]
    board.set(flying(link_ok=True, heartbeats=21, time=9.5, mission_current_time=9.4, link_outages=1))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(link_ok=True, heartbeats=22, time=10, mission_current_time=9.9, link_outages=1))
    assert board.tick(b) == Status.FAILURE and len(board.vehicle.sent) == 1  # that outage is done with


def test_resync_gives_up_waiting_for_mission_current(board):
    b = LinkResync(resync_timeout_s=2)
    board.set(flying(time=1, heartbeats=30, mission_current_time=None, link_outages=1))
    assert board.tick(b) == Status.RUNNING
    board.set(flying(time=3.5, heartbeats=31, mission_current_time=None, link_outages=1))
    assert board.tick(b) == Status.FAILURE
