from behaviours import StartMission
from tests.fakes import ACCEPTED, FAILED, TEMP_REJECTED, TIMEOUT, Status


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


def test_a_mission_start_refused_for_now_is_asked_again_soon(board):
    # Found by a fault campaign (seed 1, flight 3): MISSION_START answered TEMPORARILY_REJECTED once ended the run
    # "aborted" with the vehicle armed on the ground, although MAV_RESULT says to retry later.
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(TEMP_REJECTED)
    assert board.tick(b) == Status.RUNNING and "MISSION_START refused for now" in b.feedback_message
    assert board.vehicle.sent.count(("start_mission",)) == 1  # not at once: 0.5 s later
    board.update(time=0.6)
    assert board.tick(b) == Status.RUNNING and board.vehicle.sent.count(("start_mission",)) == 2
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_a_mode_refused_for_now_until_the_timeout_fails_saying_so(board):
    _armed(board)
    b = StartMission(timeout_s=2)
    for step in range(4):  # 0, 0.6, 1.2, 1.8 s: each answered TEMPORARILY_REJECTED, each asked again
        board.update(time=0.6 * step)
        board.tick(b)
        if not board.vehicle.last.finished:
            board.vehicle.last.finish(TEMP_REJECTED)
    board.update(time=2.5)
    assert board.tick(b) == Status.FAILURE
    assert "AUTO refused: TEMPORARILY_REJECTED (for 2 s)" in b.feedback_message
    assert ("start_mission",) not in board.vehicle.sent
