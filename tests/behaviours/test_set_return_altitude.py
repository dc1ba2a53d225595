from behaviours import SetReturnAltitude
from executive.autopilots.identity import Autopilot
from tests.fakes import Board, FakeVehicle, Status


def test_arducopter_gets_rtl_alt_in_whole_centimetres_and_only_where_it_differs(board):
    b = SetReturnAltitude(altitude_m=45.004)
    assert board.tick(b) == Status.RUNNING
    (p,) = board.vehicle.parameters
    assert (p.name, p.wanted) == ("RTL_ALT", 4500.0)
    p.finish(1500.0)
    assert board.tick(b) == Status.SUCCESS
    assert b.feedback_message == "RTL altitude 45.004 m: RTL_ALT set 4500"


def test_px4_gets_rtl_return_alt_in_metres():
    board = Board(FakeVehicle(Autopilot.PX4))
    b = SetReturnAltitude(altitude_m=52.5)
    board.tick(b)
    (p,) = board.vehicle.parameters
    assert (p.name, p.wanted) == ("RTL_RETURN_ALT", 52.5)
    p.finish(52.5)  # right already: UNCHANGED, nothing written
    assert board.tick(b) == Status.SUCCESS and "already" in b.feedback_message


def test_zero_leaves_the_autopilots_own_alone(board):
    b = SetReturnAltitude()
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == [] and b.feedback_message == "RTL altitude: the autopilot's own"


def test_refused_or_unanswered_fails_naming_the_parameter(board):
    b = SetReturnAltitude(altitude_m=30)
    board.tick(b)
    board.vehicle.parameters[-1].finish(1500.0, refuse=True)
    assert board.tick(b) == Status.FAILURE and b.feedback_message == "parameter RTL_ALT: refused, it holds 1500"
    b = SetReturnAltitude(altitude_m=30)
    board.tick(b)
    board.vehicle.parameters[-1].finish(None)
    assert board.tick(b) == Status.FAILURE and b.feedback_message == "parameter RTL_ALT: timeout"


def test_an_autopilot_without_a_known_parameter_fails_saying_so_and_sends_nothing():
    board = Board(FakeVehicle(Autopilot.OTHER))
    b = SetReturnAltitude(altitude_m=30)
    assert board.tick(b) == Status.FAILURE
    assert "no RTL altitude parameter bt-exec knows, so 30 m cannot be set" in b.feedback_message
    assert board.vehicle.sent == []


def test_halted_mid_write_cancels_it(board):
    b = SetReturnAltitude(altitude_m=30)
    board.tick(b)
    b.stop(Status.INVALID)
    assert board.vehicle.parameters[-1].cancelled
