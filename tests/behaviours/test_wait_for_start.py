"""WaitForStart: the start input, and the fleet's hold to take off in turn that lapses unless renewed."""

from __future__ import annotations

from behaviours import WaitForStart
from tests.fakes import Status


def test_waits_for_the_start_input(board):
    board.put("start", False)
    leaf = WaitForStart()
    assert board.tick(leaf) == Status.RUNNING
    board.put("start", True)
    assert board.tick(leaf) == Status.SUCCESS and board.vehicle.sent == []


def test_a_hold_not_renewed_lapses_and_the_take_off_goes_ahead(board, caplog):
    board.put("start", False)
    board.put("hold", 0)
    leaf = WaitForStart(hold_lease_s=10.0)
    board.update(time=0.0)
    assert board.tick(leaf) == Status.RUNNING
    board.put("hold", 1)  # released, held to take off in turn
    board.update(time=1.0)
    assert board.tick(leaf) == Status.RUNNING and "in turn" in leaf.feedback_message
    board.update(time=10.5)
    assert board.tick(leaf) == Status.RUNNING
    board.update(time=11.0)  # 10 s unchanged: its coordinator stopped renewing it
    assert board.tick(leaf) == Status.SUCCESS and leaf.feedback_message == "hold lapsed: taking off"
    assert "the hold to take off in turn lapsed" in caplog.text


def test_a_hold_renewed_holds_and_without_one_nothing_lapses(board):
    board.put("start", False)
    board.put("hold", 1)
    leaf = WaitForStart(hold_lease_s=10.0)
    for k in range(1, 20):  # renewed every 3 s: a new number each time
        board.put("hold", k)
        board.update(time=3.0 * k)
        assert board.tick(leaf) == Status.RUNNING
    board.put("hold", 0)  # no hold: the fleet not released yet; it waits for the start, however long
    board.update(time=1000.0)
    assert board.tick(leaf) == Status.RUNNING
    board.update(time=5000.0)
    assert board.tick(leaf) == Status.RUNNING
