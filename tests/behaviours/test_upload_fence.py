from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import UploadFence
from executive.autopilots.storage import ARDUPILOT, stored_form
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


def test_px4_gets_the_fence_but_not_the_rally_points_its_rtl_cannot_take():
    from executive.autopilots.identity import Autopilot
    from tests.fakes import Board, FakeVehicle
    board = Board(FakeVehicle(Autopilot.PX4))
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[-1].finish("accepted", items=GEOFENCE.fence_items())
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == [("download", FENCE)]
    assert board.get("fence_upload")["rally points"].startswith("not uploaded: PX4 1.17's RTL")
