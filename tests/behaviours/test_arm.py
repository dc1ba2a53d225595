from behaviours import Arm
from tests.fakes import ACCEPTED, DENIED, FAILED, TEMP_REJECTED, TIMEOUT, Autopilot, Board, FakeVehicle, Status


def test_guided_then_arm(board):
    b = Arm()
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "GUIDED")]
    assert board.tick(b) == Status.RUNNING  # no ack yet: nothing more is sent
    assert board.vehicle.sent == [("set_mode", "GUIDED")]
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "GUIDED"), ("arm",)]
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_px4_arms_in_loiter():
    board = Board(FakeVehicle(Autopilot.PX4))
    b = Arm()
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "LOITER")]


def test_never_arms_before_guided_is_acknowledged(board):
    b = Arm(retry_interval_s=1)
    board.tick(b)
    board.vehicle.last.finish(FAILED)  # GUIDED refused: no position estimate yet
    board.update(time=0.1)
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "GUIDED")]
    board.update(time=1.2)
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "GUIDED"), ("set_mode", "GUIDED")]


def test_prearm_refusals_are_retried_with_the_reason(board):
    b = Arm(retry_interval_s=2)
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.tick(b)
    board.update(statustext=("PreArm: Need Alt Estimate",))
    board.vehicle.last.finish(TEMP_REJECTED)
    assert board.tick(b) == Status.RUNNING
    assert "PreArm: Need Alt Estimate" in b.feedback_message and "TEMPORARILY_REJECTED" in b.feedback_message
    board.update(time=1.0)
    board.tick(b)
    assert board.vehicle.sent.count(("arm",)) == 1  # waits retry_interval_s
    board.update(time=2.5)
    board.tick(b)
    assert board.vehicle.sent.count(("arm",)) == 2
    board.vehicle.last.finish(FAILED)
    board.update(time=5.0)
    board.tick(b)
    board.update(time=7.5)
    board.tick(b)
    assert board.vehicle.sent.count(("arm",)) == 3
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_no_ack_is_retried(board):
    b = Arm(retry_interval_s=0)
    board.tick(b)
    board.vehicle.last.finish(TIMEOUT)
    board.tick(b)
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "GUIDED"), ("set_mode", "GUIDED")]


def test_denied_fails_at_once(board):
    b = Arm()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.tick(b)
    board.vehicle.last.finish(DENIED)
    assert board.tick(b) == Status.FAILURE
    assert "DENIED" in b.feedback_message


def test_times_out_with_the_last_refusal(board):
    b = Arm(timeout_s=5, retry_interval_s=1)
    board.tick(b)
    board.update(statustext=("PreArm: GPS 1: Bad fix",))
    board.vehicle.last.finish(FAILED)
    board.tick(b)
    board.update(time=6.0)
    assert board.tick(b) == Status.FAILURE
    assert "not armed after 5 s" in b.feedback_message and "Bad fix" in b.feedback_message


def test_terminate_cancels_the_pending_command(board):
    b = Arm()
    board.tick(b)
    req = board.vehicle.last
    b.stop(Status.INVALID)
    assert req.cancelled


def test_a_step_a_later_heartbeat_shows_done_is_done_its_ack_lost(board):
    # PX4 SITL on a loaded machine answered no command for 8 s while its HEARTBEAT showed it armed: the arming
    # was retried until the leaf gave up. The autopilot's own HEARTBEAT, sent after the command, is its word too.
    b = Arm()
    board.tick(b)
    assert board.vehicle.sent == [("set_mode", "GUIDED")]
    board.update(time=0.5, mode="GUIDED", heartbeat_age_s=0.6)  # a HEARTBEAT from before the command: not yet
    assert board.tick(b) == Status.RUNNING and board.vehicle.sent == [("set_mode", "GUIDED")]
    board.update(time=1.0, heartbeat_age_s=0.2)  # GUIDED, in one sent after it; its ack never comes
    assert board.tick(b) == Status.RUNNING and board.vehicle.sent[-1] == ("arm",)
    # The commanded mode, as if accepted: PilotOverride watches against it (none commanded, it watched nothing).
    assert board.vehicle.mode_state() == ("GUIDED", None)
    board.update(time=1.5, armed=True, heartbeat_age_s=0.6)  # armed, in one from before the arming: not yet
    assert board.tick(b) == Status.RUNNING
    board.update(time=2.0, heartbeat_age_s=0.1)
    assert board.tick(b) == Status.SUCCESS and board.vehicle.sent.count(("arm",)) == 1
