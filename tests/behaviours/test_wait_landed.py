from behaviours import WaitLanded
from executive.telemetry import mavlink
from tests.fakes import Status, flying


def test_waits_for_landed_state(board):
    board.set(flying())
    b = WaitLanded()
    assert board.tick(b) == Status.RUNNING
    board.set(flying(landed_state=mavlink.MAV_LANDED_STATE_LANDING, alt_rel_m=0.3))
    assert board.tick(b) == Status.RUNNING  # EXTENDED_SYS_STATE outranks altitude
    board.set(flying(landed_state=mavlink.MAV_LANDED_STATE_ON_GROUND, alt_rel_m=0.0))
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_fallback_without_extended_sys_state(board):
    board.set(flying(landed_state=None, alt_rel_m=10))
    b = WaitLanded()
    assert board.tick(b) == Status.RUNNING
    board.set(flying(landed_state=None, alt_rel_m=0.2))
    assert board.tick(b) == Status.SUCCESS


def test_timeout_and_terminate(board):
    board.set(flying())
    b = WaitLanded(timeout_s=5)
    board.tick(b)
    b.stop(Status.INVALID)
    board.tick(b)
    board.set(flying(time=6))
    assert board.tick(b) == Status.FAILURE
