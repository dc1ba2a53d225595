from behaviours import Disarm
from tests.fakes import ACCEPTED, FAILED, Status, flying, snapshot


def test_lets_ardupilot_disarm_by_itself(board):
    board.set(snapshot(armed=True))
    b = Disarm(grace_s=5)
    assert board.tick(b) == Status.RUNNING
    board.set(snapshot(armed=False, time=2))
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_disarms_on_the_ground_after_grace(board):
    board.set(snapshot(armed=True))
    b = Disarm(grace_s=5)
    board.tick(b)
    board.set(snapshot(armed=True, time=5.5))
    board.tick(b)
    assert board.vehicle.sent == [("disarm",)]
    board.vehicle.last.finish(FAILED)
    board.set(snapshot(armed=True, time=8))
    board.tick(b)
    assert board.vehicle.sent == [("disarm",), ("disarm",)]
    board.vehicle.last.finish(ACCEPTED)
    board.set(snapshot(armed=False, time=8.5))
    assert board.tick(b) == Status.SUCCESS


def test_never_disarms_in_the_air(board):
    board.set(flying())
    b = Disarm(grace_s=0, timeout_s=30)
    for t in range(0, 30, 5):
        board.set(flying(time=float(t)))
        assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == []
    board.set(flying(time=31.0))
    assert board.tick(b) == Status.FAILURE


def test_terminate_cancels(board):
    board.set(snapshot(armed=True))
    b = Disarm(grace_s=0)
    board.tick(b)
    req = board.vehicle.last
    b.stop(Status.INVALID)
    assert req.cancelled
