from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import WaitStandby
from tests.fakes import Status


def test_succeeds_when_standby_with_3d_fix(board):
    b = WaitStandby()
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_runs_while_booting_and_says_why(board):
    board.update(system_status=mavlink.MAV_STATE_BOOT)
    b = WaitStandby(timeout_s=30)
    assert board.tick(b) == Status.RUNNING
    assert "BOOT" in b.feedback_message
    board.update(system_status=mavlink.MAV_STATE_STANDBY, gps_fix_type=1,
                 statustext=("PreArm: Need Position Estimate",))
    assert board.tick(b) == Status.RUNNING
    assert "GPS fix type 1" in b.feedback_message and "PreArm: Need Position Estimate" in b.feedback_message
    board.update(gps_fix_type=3)
    assert board.tick(b) == Status.SUCCESS


def test_unhealthy_ekf_keeps_waiting_unless_not_required(board):
    board.update(ekf_flags=mavlink.EKF_ATTITUDE | mavlink.EKF_CONST_POS_MODE)
    assert board.tick(WaitStandby()) == Status.RUNNING
    assert board.tick(WaitStandby(require_ekf=False)) == Status.SUCCESS


def test_no_heartbeat_is_not_ready(board):
    board.update(link_ok=False)
    b = WaitStandby()
    assert board.tick(b) == Status.RUNNING
    assert "heartbeat" in b.feedback_message


def test_times_out(board):
    board.update(gps_fix_type=1, time=100.0)
    b = WaitStandby(timeout_s=10)
    assert board.tick(b) == Status.RUNNING
    board.update(time=111.0)
    assert board.tick(b) == Status.FAILURE
    assert "not ready after 10 s" in b.feedback_message


def test_terminate_mid_wait_sends_nothing(board):
    board.update(gps_fix_type=0)
    b = WaitStandby()
    board.tick(b)
    b.stop(Status.INVALID)
    assert b.status == Status.INVALID
    assert board.vehicle.sent == []


def test_arducopter_without_an_ekf_report_yet_is_not_ready(board):
    # Seen on ArduCopter SITL under load: STANDBY and a 3D fix before the first EKF_STATUS_REPORT, while its
    # GLOBAL_POSITION_INT still said 0/0. "Ready" then planned the route from 6,000 km away.
    from tests.fakes import snapshot
    b = WaitStandby()
    board.set(snapshot(ekf_flags=None))
    assert board.tick(b) == Status.RUNNING and "no EKF_STATUS_REPORT yet" in b.feedback_message
    board.set(snapshot(ekf_flags=None, mav_autopilot=mavlink.MAV_AUTOPILOT_PX4))  # PX4 sends none: not waited for
    assert board.tick(b) == Status.SUCCESS
