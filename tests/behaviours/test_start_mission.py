from behaviours import StartMission
from tests.fakes import ACCEPTED, FAILED, TIMEOUT, Status


def _armed(board):
    board.update(armed=True, mode="GUIDED")


def test_auto_then_mission_start(board):
    _armed(board)
    b = StartMission()
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "AUTO")]
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "AUTO"), ("start_mission",)]
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_refused_auto_fails_without_start(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(FAILED)
    assert board.tick(b) == Status.FAILURE
    assert "AUTO refused: FAILED" in b.feedback_message
    assert ("start_mission",) not in board.vehicle.sent


def test_unanswered_start_fails(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(TIMEOUT)
    assert board.tick(b) == Status.FAILURE
    assert "MISSION_START refused: TIMEOUT" in b.feedback_message


def test_heartbeat_lag_is_not_a_disarm_but_a_disarm_is(board):
    b = StartMission()
    assert board.tick(b) == Status.RUNNING  # not armed in the heartbeat yet: fine
    board.update(armed=True)
    board.tick(b)
    board.update(armed=False)  # ArduCopter's idle disarm
    assert board.tick(b) == Status.FAILURE
    assert "disarmed" in b.feedback_message


def test_timeout(board):
    _armed(board)
    b = StartMission(timeout_s=3)
    board.tick(b)
    board.update(time=4.0)
    assert board.tick(b) == Status.FAILURE


def test_terminate_cancels(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    req = board.vehicle.last
    b.stop(Status.INVALID)
    assert req.cancelled


def test_a_refusal_while_disarmed_says_the_vehicle_disarmed_itself(board):
    # At speed-up 20 with 20 % loss, ArduCopter's idle disarm came before MISSION_START; the summary said only
    # "MISSION_START refused: FAILED".
    b = StartMission()
    board.tick(b)  # the HEARTBEAT never showed the arming
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(FAILED)
    assert board.tick(b) == Status.FAILURE
    assert "MISSION_START refused: FAILED; the vehicle is not armed" in b.feedback_message
    assert "DISARM_DELAY" in b.feedback_message
