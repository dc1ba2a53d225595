from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import UploadMission
from executive.mavlink.mission_items import MissionItem, home_placeholder
from executive.mission.types import MissionPlan
from tests.fakes import Status

ITEMS = (home_placeholder(), MissionItem.at(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 40),
         MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, -30.07, -51.12, 40),
         MissionItem(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=mavlink.MAV_FRAME_MISSION))


# What ArduCopter hands back (measured on SITL): its own home at seq 0, frame 3 for a
# position, frame 0 for a command without one.
AP_BACK = [MissionItem.at(16, -35.36, 149.16, 584, frame=0),
           MissionItem.at(mavlink.MAV_CMD_NAV_TAKEOFF, 0, 0, 40, frame=3),
           MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, -30.07, -51.12, 40, frame=3),
           MissionItem(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=0)]


def _setup(board):
    board.put("mission_plan", MissionPlan(ITEMS, (2,), 3, True))
    return UploadMission()


def test_upload_then_verify(board):
    b = _setup(board)
    assert board.tick(b) == Status.RUNNING
    up = board.vehicle.transfers[0]
    assert board.vehicle.sent == [("upload", 4)]
    up.finish("accepted", seconds=0.2)
    assert board.tick(b) == Status.RUNNING
    down = board.vehicle.transfers[1]
    assert board.vehicle.sent[-1] == ("download",)
    assert board.tick(b) == Status.RUNNING
    down.finish("accepted", items=AP_BACK, seconds=0.1)
    assert board.tick(b) == Status.SUCCESS
    report = board.get("upload")
    assert (report.result, report.items, report.verified, report.seconds, report.verify_s) == \
        ("accepted", 4, True, 0.2, 0.1)


def test_nack_fails_with_the_reason(board):
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[0].finish("no_space")
    assert board.tick(b) == Status.FAILURE
    assert "no_space" in b.feedback_message
    assert board.get("upload").result == "no_space"
    assert [s[0] for s in board.vehicle.sent] == ["upload"]


def test_exhausted_retries_fail(board):
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[0].finish("timeout")
    assert board.tick(b) == Status.FAILURE
    assert "timeout" in b.feedback_message


def test_partial_read_back_fails(board):
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[0].finish("accepted")
    board.tick(b)
    board.vehicle.transfers[1].finish("accepted", items=list(ITEMS[:2]))
    assert board.tick(b) == Status.FAILURE
    assert "read-back differs" in b.feedback_message
    assert board.get("upload").verified is False


def test_different_item_fails(board):
    b = _setup(board)
    board.tick(b)
    board.vehicle.transfers[0].finish("accepted")
    board.tick(b)
    wrong = list(AP_BACK)
    wrong[2] = MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, -30.08, -51.12, 40, frame=3)
    board.vehicle.transfers[1].finish("accepted", items=wrong)
    assert board.tick(b) == Status.FAILURE
    assert b.feedback_message == "read-back differs: item 2 (NAV_WAYPOINT): latitude (degE7) sent -300700000, " \
        "stored -300800000"
    assert board.get("upload").detail == b.feedback_message.removeprefix("read-back differs: ")


def test_without_verify(board):
    board.put("mission_plan", MissionPlan(ITEMS, (2,), 3, True))
    b = UploadMission(verify=False)
    board.tick(b)
    board.vehicle.transfers[0].finish("accepted")
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == [("upload", 4)]


def test_terminate_cancels_the_transfer(board):
    b = _setup(board)
    board.tick(b)
    b.stop(Status.INVALID)
    assert board.vehicle.sent == [("upload", 4), ("cancel", "upload")]
    assert board.vehicle.transfers[0].cancelled


def test_terminate_after_success_cancels_nothing(board):
    b = UploadMission(verify=False)
    board.put("mission_plan", MissionPlan(ITEMS, (2,), 3, True))
    board.tick(b)
    board.vehicle.transfers[0].finish("accepted")
    board.tick(b)
    b.stop(Status.INVALID)
    assert ("cancel", "upload") not in board.vehicle.sent


def test_lost_final_ack_is_settled_by_the_read_back(board):
    b = _setup(board)
    board.tick(b)
    up = board.vehicle.transfers[0]
    up.last_item_requested = True
    up.finish("timeout")
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent[-1] == ("download",)
    board.vehicle.transfers[1].finish("accepted", items=list(AP_BACK))
    assert board.tick(b) == Status.SUCCESS
    assert "final ack lost" in b.feedback_message
    assert board.get("upload").verified


def test_timeout_before_the_last_request_fails_without_read_back(board):
    b = _setup(board)
    board.tick(b)
    up = board.vehicle.transfers[0]
    up.last_item_requested = False
    up.finish("timeout")
    assert board.tick(b) == Status.FAILURE
    assert ("download",) not in board.vehicle.sent
