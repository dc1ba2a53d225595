from behaviours import PilotOverride
from tests.fakes import ACCEPTED, Status, flying


def _commanded(board, mode):
    req = board.vehicle.set_mode(mode)
    req.finish(ACCEPTED)
    board.vehicle.mode_state()


def test_quiet_until_the_executive_commands_a_mode(board):
    b = PilotOverride()
    board.set(flying(mode="LOITER"))
    assert board.tick(b) == Status.FAILURE


def test_a_mode_nobody_commanded_is_an_override(board):
    b = PilotOverride()
    _commanded(board, "AUTO")
    board.set(flying(mode="AUTO"))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="LOITER", time=1))
    assert board.tick(b) == Status.SUCCESS
    assert board.get("emergency") == ("pilot_override",)
    assert "pilot switched to LOITER" in board.get("emergency_detail")["pilot_override"]
    assert board.vehicle.relinquished_reason.startswith("pilot")
    board.set(flying(mode="AUTO", time=2))
    assert board.tick(b) == Status.SUCCESS  # latched: never fights back


def test_failsafe_rtl_is_recorded_as_the_autopilot(board):
    b = PilotOverride()
    _commanded(board, "AUTO")
    board.set(flying(mode="AUTO"))
    board.tick(b)
    board.set(flying(mode="RTL", statustext=("Radio Failsafe",), time=1))
    assert board.tick(b) == Status.SUCCESS
    assert "autopilot failsafe (Radio Failsafe)" in board.get("emergency_detail")["pilot_override"]


def test_heartbeat_lag_after_a_commanded_change_is_tolerated(board):
    b = PilotOverride()
    _commanded(board, "GUIDED")
    board.set(flying(mode="GUIDED"))
    board.tick(b)
    _commanded(board, "AUTO")
    board.set(flying(mode="GUIDED", time=0.5))  # ack arrived, heartbeat not yet
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="AUTO", time=1.0))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="GUIDED", time=2.0))  # back to the old mode after the new one showed
    assert board.tick(b) == Status.SUCCESS


def test_pending_request_and_allowed_modes(board):
    b = PilotOverride(also_allowed=["LOITER"])
    _commanded(board, "AUTO")
    board.set(flying(mode="AUTO"))
    board.tick(b)
    board.set(flying(mode="LOITER", time=1))
    assert board.tick(b) == Status.FAILURE
    board.vehicle.set_mode("RTL")  # still pending
    board.set(flying(mode="RTL", time=2))
    assert board.tick(b) == Status.FAILURE


def test_link_down_is_not_an_override(board):
    b = PilotOverride()
    _commanded(board, "AUTO")
    board.set(flying(mode="LOITER", link_ok=False))
    assert board.tick(b) == Status.FAILURE
