"""WaitForInput against bt-exec's fake blackboard."""

from bt_exec_payload import WaitForInput

from executive.sdk import Board, Status


def test_it_waits_for_its_input_and_commands_nothing():
    board = Board()
    board.put("drop_zone_clear", False)
    leaf = WaitForInput(input="drop_zone_clear", timeout_s=30)
    assert board.tick(leaf) == Status.RUNNING
    board.put("drop_zone_clear", True)
    assert board.tick(leaf) == Status.SUCCESS and board.vehicle.sent == []


def test_it_fails_after_its_timeout():
    board = Board()
    board.put("drop_zone_clear", False)
    leaf = WaitForInput(input="drop_zone_clear", timeout_s=5)
    board.tick(leaf)
    board.update(time=6.0)
    assert board.tick(leaf) == Status.FAILURE and leaf.feedback_message == "the input was not set after 5 s"
