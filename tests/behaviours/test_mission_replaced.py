"""MissionReplaced: another ground station's mission on board, told apart from the executive's own writes."""

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours import MissionReplaced, PilotOverride
from executive.mavlink.mission_items import MissionItem
from executive.mission.types import MissionPlan
from tests.fakes import ACCEPTED, Status, flying

# ArduPilot's survey: home, take-off, ten PoIs, RTL (13 items).
SURVEY = MissionPlan(tuple(MissionItem(16) for _ in range(12)) + (MissionItem(20),), tuple(range(2, 12)),
                     end_seq=12, home_slot=True)


def _flying(board, **fields):
    board.put("mission_plan", SURVEY)
    fields.setdefault("own_mission_writes", 3)
    fields.setdefault("own_mission_write_time", 0.0)
    fields.setdefault("mission_current_time", fields.get("time", 0.0))  # MISSION_CURRENT just heard
    board.set(flying(mode="AUTO", **fields))


def test_the_executives_own_mission_flying_forward_is_not_replaced(board):
    b = MissionReplaced()
    for n, seq in enumerate((1, 2, 3, 3, 4, 5), start=5):
        _flying(board, mission_current_seq=seq, mission_total=13, time=n)
        assert board.tick(b) == Status.FAILURE
    assert board.get("emergency") == () and board.vehicle.relinquished_reason is None


def test_mission_current_going_back_with_nothing_sent_is_replaced_and_hands_off(board):
    # Measured on ArduCopter 4.1 SITL: another link's upload says nothing on ours; its "set current item 1"
    # sends MISSION_CURRENT from 4 to 1.
    b = MissionReplaced()
    _flying(board, mission_current_seq=4, time=10)
    assert board.tick(b) == Status.FAILURE
    _flying(board, mission_current_seq=1, time=10.5)
    assert board.tick(b) == Status.SUCCESS
    assert board.get("emergency") == ("mission_replaced",)
    assert "went back from item 4 to 1" in board.get("emergency_detail")["mission_replaced"]
    assert board.vehicle.relinquished_reason.startswith("the mission was replaced")
    _flying(board, mission_current_seq=2, time=11)
    assert board.tick(b) == Status.SUCCESS  # latched


def test_our_own_set_current_or_upload_sending_it_back_is_ours(board):
    b = MissionReplaced()
    _flying(board, mission_current_seq=6, time=10)
    board.tick(b)
    # ChangeMission uploaded and set item 3: a write of ours, and MISSION_CURRENT settling after it.
    _flying(board, mission_current_seq=3, own_mission_writes=5, own_mission_write_time=11, time=11.2)
    assert board.tick(b) == Status.FAILURE
    _flying(board, mission_current_seq=3, own_mission_writes=5, own_mission_write_time=11, time=20)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()


def test_a_total_not_the_plans_is_replaced_once_settled(board):
    b = MissionReplaced()
    _flying(board, mission_current_seq=4, mission_total=6, own_mission_count=13, own_mission_write_time=9, time=10)
    assert board.tick(b) == Status.FAILURE  # within the settling of our own write
    _flying(board, mission_current_seq=4, mission_total=6, own_mission_write_time=9, time=13)
    assert board.tick(b) == Status.SUCCESS
    assert "has 6 items (MISSION_CURRENT.total), the executive uploaded 13" in \
        board.get("emergency_detail")["mission_replaced"]


def test_quiet_while_our_upload_is_under_way_and_until_a_mission_current_after_it(board):
    # PX4 SITL under load: 12 items took over 3 s to upload, PX4 saying total 0 (UINT16_MAX) meanwhile.
    b = MissionReplaced()
    _flying(board, mission_total=0, own_upload_open=True, own_mission_write_time=1, time=8)
    assert board.tick(b) == Status.FAILURE
    # Acked at 9; the last MISSION_CURRENT heard is older than that plus the settling.
    _flying(board, mission_total=0, own_mission_write_time=9, mission_current_time=10, time=30)
    assert board.tick(b) == Status.FAILURE
    _flying(board, mission_total=13, own_mission_write_time=9, mission_current_time=12.5, time=31)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()


def test_quiet_after_our_upload_was_refused_what_is_on_board_is_not_known(board):
    b = MissionReplaced()
    _flying(board, mission_current_seq=4, mission_total=0, own_upload_refused=True, own_mission_write_time=1,
            time=30)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()


def test_our_change_in_flight_read_back_slowly_is_ours_though_the_plan_is_still_the_old_one(board):
    # Seen on PX4 SITL under load: ChangeMission's 14 items accepted, its read-back taking over 3 s, the plan key
    # still the 13 items of before, MISSION_CURRENT.total 14.
    b = MissionReplaced()
    _flying(board, mission_current_seq=2, mission_total=14, own_mission_count=14, own_mission_write_time=11.6,
            time=14.6)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()


def test_a_flight_plan_received_no_upload_of_ours_accounts_for(board):
    b = MissionReplaced()
    _flying(board, mission_current_seq=4, foreign_plans=0, time=10)
    assert board.tick(b) == Status.FAILURE
    _flying(board, mission_current_seq=4, foreign_plans=1, time=10.1)
    assert board.tick(b) == Status.SUCCESS
    assert "Flight plan received" in board.get("emergency_detail")["mission_replaced"]


def test_items_beyond_the_plan(board):
    b = MissionReplaced()
    _flying(board, mission_current_seq=20, time=10)
    assert board.tick(b) == Status.SUCCESS
    assert "MISSION_CURRENT 20, beyond the executive's 13 items" in board.get("emergency_detail")["mission_replaced"]


def test_a_plan_that_jumps_goes_back_by_itself(board):
    plan = MissionPlan(tuple(MissionItem(16) for _ in range(5)) + (MissionItem(mavlink.MAV_CMD_DO_JUMP),
                       MissionItem(20)), (2, 3, 4), end_seq=6, home_slot=True)
    b = MissionReplaced()
    board.put("mission_plan", plan)
    board.set(flying(mode="AUTO", mission_current_seq=4, mission_current_time=10, time=10))
    board.tick(b)
    board.set(flying(mode="AUTO", mission_current_seq=2, mission_current_time=11, time=11))
    assert board.tick(b) == Status.FAILURE


def test_quiet_before_a_plan_on_the_ground_and_after_a_pilots_takeover(board):
    b = MissionReplaced()
    board.set(flying(mode="AUTO", mission_current_seq=20, time=10))
    assert board.tick(b) == Status.FAILURE  # no plan yet
    board.put("mission_plan", SURVEY)
    board.vehicle.relinquish("pilot switched to LOITER")
    board.set(flying(mode="AUTO", mission_current_seq=20, time=11))
    assert board.tick(b) == Status.FAILURE


def test_a_pilot_override_stays_quiet_once_the_mission_replaced_handed_off(board):
    req = board.vehicle.set_mode("AUTO")
    req.finish(ACCEPTED)
    board.vehicle.mode_state()
    replaced, override = MissionReplaced(), PilotOverride()
    _flying(board, mission_current_seq=4, time=10)
    board.tick(replaced), board.tick(override)
    _flying(board, mission_current_seq=1, time=11)
    assert board.tick(replaced) == Status.SUCCESS
    _flying(board, mission_current_seq=3, time=12)
    board.set(flying(mode="RTL", mission_current_seq=3, time=20))  # the other station's mission returns
    assert board.tick(override) == Status.FAILURE
    assert board.get("emergency") == ("mission_replaced",)
