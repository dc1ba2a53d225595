from behaviours import LandNow, ReturnToLaunch, WaitLanded
from tests.fakes import ACCEPTED, FAILED, Status, flying, snapshot


def test_rtl_commands_once_and_holds_until_disarmed(board):
    board.set(flying())
    b = ReturnToLaunch()
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "RTL")]
    board.vehicle.last.finish(ACCEPTED)
    board.set(flying(mode="RTL", time=1))
    assert board.tick(b) == Status.RUNNING
    board.set(snapshot(armed=True, mode="RTL", time=60))
    assert board.tick(b) == Status.RUNNING  # touched down, ArduPilot disarms by itself
    board.set(snapshot(mode="RTL", time=62))
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == [("set_mode", "RTL")]


def test_refused_rtl_is_asked_again(board):
    board.set(flying())
    b = ReturnToLaunch()
    board.tick(b)
    board.vehicle.last.finish(FAILED)
    board.set(flying(time=1))
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "RTL")]
    board.set(flying(time=2.5))
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "RTL"), ("set_mode", "RTL")]


def test_land_replaces_rtl(board):
    board.set(flying(mode="RTL"))
    b = LandNow()
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "LAND")]


def test_nothing_is_commanded_on_the_ground(board):
    board.set(snapshot())
    assert board.tick(ReturnToLaunch()) == Status.SUCCESS
    assert board.tick(LandNow()) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_after_relinquish_it_only_watches(board):
    board.vehicle.relinquish("pilot")
    board.set(flying())
    b = ReturnToLaunch()
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("relinquish",)]


def test_terminate_cancels(board):
    board.set(flying())
    b = ReturnToLaunch()
    board.tick(b)
    req = board.vehicle.last
    b.stop(Status.INVALID)
    assert req.cancelled


def test_watch_sends_nothing(board):
    board.set(flying(mode="LOITER"))
    b = WaitLanded(until_disarmed=True, report=True, timeout_s=100)
    assert board.tick(b) == Status.RUNNING
    board.set(snapshot(time=50))
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []
    b2 = WaitLanded(until_disarmed=True, report=True, timeout_s=10)
    board.set(flying(time=0))
    board.tick(b2)
    board.set(flying(time=11))
    assert board.tick(b2) == Status.FAILURE
