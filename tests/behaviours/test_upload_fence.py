from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import UploadFence
from executive.autopilots.ardupilot import STORAGE as ARDUPILOT
from executive.autopilots.storage import stored_form
from executive.mission.fence import AutopilotFence, FenceShape, Geofence, RallyPoint
from tests.fakes import SQUARE, Status, put_fenced_mission

FENCE, RALLY = mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY
GEOFENCE = Geofence((FenceShape(True, SQUARE),), rally=(RallyPoint(-30.0729, -51.1190, 30.4),))


def _setup(board, mode=AutopilotFence.ENABLE, fence=GEOFENCE):
    put_fenced_mission(board, fence, mode)
    return UploadFence()


def test_each_list_is_read_then_uploaded_and_verified(board):
    b = _setup(board)
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("download", FENCE)]
    board.vehicle.transfers[-1].finish("accepted", items=[])  # an autopilot with no fence yet
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent[-1] == ("upload", 4, FENCE)
    board.vehicle.transfers[-1].finish("accepted")
    board.tick(b)
    assert board.vehicle.sent[-1] == ("download", FENCE)
    # What ArduCopter keeps: frame 0, the vertex count whole.
    board.vehicle.transfers[-1].finish("accepted", items=[stored_form(i, ARDUPILOT) for i in GEOFENCE.fence_items()])
    board.tick(b)
    assert board.vehicle.sent[-1] == ("download", RALLY)
    stored = [stored_form(i, ARDUPILOT) for i in GEOFENCE.rally_items()]
    assert stored[0].z == 30.0  # ArduCopter keeps whole metres
    board.vehicle.transfers[-1].finish("accepted", items=stored)
    assert board.tick(b) == Status.SUCCESS
    assert board.get("fence_upload") == {"fence": "4 uploaded and verified", "rally points": "1 on board already"}
    assert b.feedback_message == "on board: fence 4 uploaded and verified, rally points 1 on board already"


def test_a_fence_the_autopilot_refuses_fails_with_its_reason(board):
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[-1].finish("accepted", items=[])
    board.tick(b)
    up = board.vehicle.transfers[-1]
    up.detail = "item 2 refused"
    up.finish("invalid_param1")  # ERROR, DENIED or OPERATION_CANCELLED would be sent again (UploadAndVerify)
    assert board.tick(b) == Status.FAILURE
    assert b.feedback_message.startswith("fence: upload failed: invalid_param1 (item 2 refused); the autopilot "
                                         "refuses the items as they are: not sent again")


def test_an_autopilot_without_fences_flies_on_the_guard_alone_unless_upload_is_asked(board):
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[-1].finish("unsupported")
    board.tick(b)
    board.vehicle.transfers[-1].finish("unsupported")
    assert board.tick(b) == Status.SUCCESS
    assert board.get("fence_upload") == {"fence": "not supported by the autopilot",
                                         "rally points": "not supported by the autopilot"}
    strict = _setup(board, AutopilotFence.UPLOAD)
    board.tick(strict)
    board.vehicle.transfers[-1].finish("unsupported")
    assert board.tick(strict) == Status.FAILURE
    assert "autopilot_fence upload refuses to fly" in strict.feedback_message


def test_off_sends_nothing(board):
    b = _setup(board, AutopilotFence.OFF)
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_halted_it_cancels_the_read(board):
    b = _setup(board)
    board.tick(b)
    b.stop(Status.INVALID)
    assert board.vehicle.transfers[-1].cancelled


def test_px4_gets_its_rally_points_uploaded_even_when_its_read_back_shows_them_on_board():
    """PX4 reads a rally point back in frame 6 whether it keeps it in 3 (its RTL lands there) or in 6 (its RTL
    says "unsupported MAV_FRAME" and flies off), so a rally list found on board is sent again, in frame 3."""
    from executive.autopilots.identity import Autopilot
    from executive.autopilots.px4 import STORAGE as PX4
    from tests.fakes import Board, FakeVehicle
    board = Board(FakeVehicle(Autopilot.PX4))
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[-1].finish("accepted", items=[stored_form(i, PX4) for i in GEOFENCE.fence_items()])
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent[-1] == ("download", RALLY)
    on_board = [stored_form(i, PX4) for i in GEOFENCE.rally_items()]
    assert on_board[0].frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    board.vehicle.transfers[-1].finish("accepted", items=on_board)
    board.tick(b)
    assert board.vehicle.sent[-1] == ("upload", 1, RALLY)
    assert board.vehicle.transfers[-1].items[0].frame == mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT
    board.vehicle.transfers[-1].finish("accepted")
    board.tick(b)
    board.vehicle.transfers[-1].finish("accepted", items=on_board)
    assert board.tick(b) == Status.SUCCESS
    assert board.get("fence_upload") == {"fence": "4 on board already", "rally points": "1 uploaded and verified"}
