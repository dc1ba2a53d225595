"""PayloadRelease against bt-exec's fakes (executive.sdk), as bt-exec's own leaves are tested."""

from bt_exec_payload import PayloadRelease
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.sdk import FAILED, TEMP_REJECTED, Board, Status, flying


def test_a_servo_release_is_one_do_set_servo_and_success_on_its_ack():
    board = Board()
    board.set(flying())
    leaf = PayloadRelease(servo=10, pwm=1800)
    assert board.tick(leaf) == Status.RUNNING
    assert board.vehicle.sent == [("command", mavlink.MAV_CMD_DO_SET_SERVO, 10, 1800)]
    board.vehicle.last.finish()
    assert board.tick(leaf) == Status.SUCCESS and board.get("payload_released") is True


def test_the_gripper_is_asked_again_while_temporarily_rejected_and_a_refusal_fails():
    board = Board()
    board.set(flying(time=0.0))
    leaf = PayloadRelease(method="gripper")
    board.tick(leaf)
    board.vehicle.last.finish(TEMP_REJECTED)
    board.update(time=1.5)
    board.tick(leaf)
    assert [s[1:] for s in board.vehicle.sent] == [(mavlink.MAV_CMD_DO_GRIPPER, 1, 0)] * 2
    board.vehicle.last.finish(FAILED)
    assert board.tick(leaf) == Status.FAILURE and leaf.feedback_message == "release refused: FAILED"
    assert board.get("payload_released") is False


def test_nothing_is_released_on_the_ground():
    board = Board()
    leaf = PayloadRelease()
    assert board.tick(leaf) == Status.FAILURE and board.vehicle.sent == []
