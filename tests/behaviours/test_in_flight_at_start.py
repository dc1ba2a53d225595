"""A restart in the air (issue 13): found armed, the pre-flight stages upload nothing and arm nothing; the
mission on board is attached to if it is this one, else the executive only watches and says why."""

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import Arm, StartMission, UploadMission, WaitStandby
from executive.mission.types import MissionPlan
from tests.behaviours.test_upload_mission import AP_BACK, ITEMS
from tests.fakes import ACCEPTED, Status, flying, snapshot


def test_wait_standby_does_not_wait_for_an_armed_vehicle_and_says_so(board):
    b = WaitStandby()
    board.set(flying(mode="AUTO"))
    assert board.tick(b) == Status.SUCCESS
    assert board.get("in_flight_at_start") is True and "already armed (AUTO)" in b.feedback_message


def test_on_the_ground_it_is_not_in_flight(board):
    b = WaitStandby()
    board.set(snapshot())
    assert board.tick(b) == Status.SUCCESS and board.get("in_flight_at_start") is False


def _attaching(board):
    board.put("in_flight_at_start", True)
    board.put("mission_plan", MissionPlan(ITEMS, (2,), 3, True))
    board.set(flying(mode="AUTO", mission_current_seq=2))
    return UploadMission()


def test_in_flight_the_mission_on_board_is_read_back_never_uploaded_and_attached_to(board):
    b = _attaching(board)
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("download",)]
    board.vehicle.transfers[0].finish("accepted", items=AP_BACK, seconds=0.1)
    assert board.tick(b) == Status.SUCCESS
    assert "attached in flight" in b.feedback_message and board.get("upload").verified
    assert [s[0] for s in board.vehicle.sent] == ["download"] and board.vehicle.relinquished_reason is None


def test_in_flight_with_another_mission_it_only_watches_and_says_why(board):
    b = _attaching(board)
    board.tick(b)
    other = list(AP_BACK)
    other[2] = other[2].__class__.at(mavlink.MAV_CMD_NAV_WAYPOINT, -30.08, -51.12, 40, frame=3)
    board.vehicle.transfers[0].finish("accepted", items=other, seconds=0.1)
    assert board.tick(b) == Status.RUNNING
    assert b.feedback_message.startswith("watching only: the mission on board is not this one (item 2")
    assert board.vehicle.relinquished_reason.startswith("in flight at the start")
    board.set(flying(mode="RTL", time=30))
    assert board.tick(b) == Status.RUNNING
    board.set(snapshot(time=60))  # landed and disarmed
    assert board.tick(b) == Status.FAILURE
    assert "watched to the ground, commanding nothing" in b.feedback_message
    assert [s[0] for s in board.vehicle.sent] == ["download", "relinquish"]


def test_in_flight_an_unreadable_mission_is_watched_too(board):
    b = _attaching(board)
    board.tick(b)
    board.vehicle.transfers[0].finish("timeout")
    assert board.tick(b) == Status.RUNNING and "could not be read (timeout)" in b.feedback_message


def test_arm_and_start_command_nothing_for_a_vehicle_armed_before_the_start(board):
    board.put("in_flight_at_start", True)
    board.set(flying(mode="LOITER"))
    arm, start = Arm(), StartMission()
    assert board.tick(arm) == Status.SUCCESS and "not commanded" in arm.feedback_message
    assert board.tick(start) == Status.SUCCESS and "attached in LOITER" in start.feedback_message
    assert board.vehicle.sent == []


def test_a_start_of_its_own_cut_short_on_the_ground_is_made_again_not_attached_to(board):
    # Campaign seed 1, flight 430 (loss:0.181): a link blip halted StartMission after MISSION_START; the stages
    # before it ran again, WaitStandby took the vehicle it had armed for one to attach to, and StartMission
    # attached on the ground: ArduCopter, armed in AUTO, waited for a MISSION_START, disarmed itself, and the run
    # waited for ever.
    board.update(armed=True, mode="GUIDED")
    start = StartMission()
    board.tick(start)
    board.vehicle.last.finish(ACCEPTED)  # AUTO
    board.tick(start)
    assert board.vehicle.sent[-1] == ("start_mission",)
    start.stop(Status.INVALID)  # LinkLost took over
    board.put("in_flight_at_start", True)  # WaitStandby, run again, found it armed
    board.update(mode="AUTO")
    assert board.tick(start) == Status.RUNNING and board.vehicle.sent[-1] == ("set_mode", "AUTO")
    # Its MISSION_START had got through: it flies; attached, nothing commanded.
    again = len(board.vehicle.sent)
    start.stop(Status.INVALID)
    board.set(flying(mode="AUTO"))
    assert board.tick(start) == Status.SUCCESS and "attached in AUTO" in start.feedback_message
    assert len(board.vehicle.sent) == again


def test_armed_by_this_run_before_a_halt_on_the_ground_the_mission_is_started_not_attached_to(board):
    # The same one stage earlier: Arm halted after its arming got through, its ACK lost; run again, WaitStandby
    # found the vehicle armed. This run commanded a mode (Arm's GUIDED): the vehicle is its own, not found armed.
    board.vehicle.commanded_mode = "GUIDED"
    board.put("in_flight_at_start", True)
    board.update(armed=True, mode="GUIDED")
    start = StartMission()
    assert board.tick(start) == Status.RUNNING and board.vehicle.sent == [("set_mode", "AUTO")]
