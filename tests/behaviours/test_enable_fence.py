from behaviours import EnableFence
from executive.autopilots.identity import Autopilot
from executive.mission.fence import AutopilotFence, FenceShape, Geofence
from tests.fakes import SQUARE, FakeVehicle, Status, put_fenced_mission

GEOFENCE = Geofence((FenceShape(True, SQUARE),), max_distance_m=800, max_altitude_m=120)


def _setup(board, mode=AutopilotFence.ENABLE, fence=GEOFENCE):
    put_fenced_mission(board, fence, mode)
    return EnableFence()


def test_only_what_differs_is_written_and_listed(board):
    b = _setup(board)
    assert board.tick(b) == Status.RUNNING
    asked = {p.name: p.wanted for p in board.vehicle.parameters}
    assert asked == {"FENCE_TYPE": 7.0, "FENCE_ACTION": 1.0, "FENCE_ALT_MAX": 120, "FENCE_RADIUS": 800,
                     "FENCE_ENABLE": 1.0}
    held = {"FENCE_TYPE": 7.0, "FENCE_ACTION": 1.0, "FENCE_ALT_MAX": 100.0, "FENCE_RADIUS": 150.0, "FENCE_ENABLE": 0.0}
    for p in board.vehicle.parameters[:-1]:
        p.finish(held[p.name])
    assert board.tick(b) == Status.RUNNING  # FENCE_ENABLE not answered yet
    board.vehicle.parameters[-1].finish(0.0)
    assert board.tick(b) == Status.SUCCESS
    assert board.get("fence_parameters") == {"FENCE_ALT_MAX": 120.0, "FENCE_RADIUS": 800.0, "FENCE_ENABLE": 1.0}


def test_a_refused_parameter_fails_naming_it(board):
    b = _setup(board)
    board.tick(b)
    for p in board.vehicle.parameters:
        p.finish(5.0, refuse=p.name == "FENCE_RADIUS")
    assert board.tick(b) == Status.FAILURE
    assert b.feedback_message == "parameter FENCE_RADIUS: refused, it holds 5"


def test_px4_gets_its_own_parameters():
    from tests.fakes import Board
    board = Board(FakeVehicle(Autopilot.PX4))
    b = _setup(board)
    board.tick(b)
    assert [(p.name, p.wanted) for p in board.vehicle.parameters] == [
        ("GF_MAX_HOR_DIST", 800), ("GF_MAX_VER_DIST", 120), ("GF_ACTION", 3.0)]


def test_upload_only_checks_the_autopilots_fence_is_on(board):
    b = _setup(board, AutopilotFence.UPLOAD)
    board.tick(b)
    (p,) = board.vehicle.parameters
    assert (p.name, p.wanted) == ("FENCE_ENABLE", None)
    p.finish(0.0)
    assert board.tick(b) == Status.FAILURE
    assert b.feedback_message == "the autopilot's fence is off (FENCE_ENABLE 0): autopilot_fence upload refuses to fly"


def test_no_fence_or_off_writes_nothing(board):
    for b in (_setup(board, fence=Geofence()), _setup(board, AutopilotFence.OFF)):
        assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []
