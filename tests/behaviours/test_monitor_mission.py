from behaviours import MonitorMission
from executive.mavlink.mission_items import MissionItem
from executive.mission.progress import Progress
from executive.mission.types import MissionPlan
from tests.fakes import Status, flying

PLAN = MissionPlan(tuple(MissionItem(16) for _ in range(6)), (2, 3, 4), 5, True)


def test_follows_progress_to_the_final_item(board):
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=1))
    b = MonitorMission()
    assert board.tick(b) == Status.RUNNING
    assert board.get("progress") == Progress(0, 3, 1, (), ())
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2)))
    assert board.tick(b) == Status.RUNNING
    assert board.get("progress") == Progress(1, 3, 3, (), (1,))
    board.set(flying(mission_current_seq=5, mission_reached=(1, 2, 3, 4)))
    assert board.tick(b) == Status.SUCCESS
    assert board.get("progress") == Progress(3, 3, 5, (), (1, 2, 3))
    assert board.get("progress").pois_unconfirmed == ()
    assert board.vehicle.sent == []


def test_disarm_before_the_end_fails(board):
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=2))
    b = MonitorMission()
    board.tick(b)
    board.set(flying(mission_current_seq=2, armed=False))
    assert board.tick(b) == Status.FAILURE


def test_timeout(board):
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=2))
    b = MonitorMission(timeout_s=10)
    board.tick(b)
    board.set(flying(mission_current_seq=2, time=11))
    assert board.tick(b) == Status.FAILURE


def test_terminate_mid_mission(board):
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=2))
    b = MonitorMission()
    board.tick(b)
    b.stop(Status.INVALID)
    assert board.vehicle.sent == []


def test_pois_passed_during_an_outage_count_and_are_listed_unconfirmed(board):
    # PoIs at seq 2, 3, 4; ITEM_REACHED for 3 and 4 were lost with the link; MISSION_CURRENT says 5.
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2)))
    b = MonitorMission()
    board.tick(b)
    b.stop(Status.INVALID)  # the link-lost branch holds the tree
    board.set(flying(mission_current_seq=5, mission_reached=(1, 2)))
    assert board.tick(MonitorMission()) == Status.SUCCESS
    assert board.get("progress") == Progress(3, 3, 5, (2, 3), (1, 2, 3))


def test_the_highest_seq_survives_an_interruption_and_a_mission_current_going_back(board):
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=4, mission_reached=(1, 2, 3)))
    b = MonitorMission()
    board.tick(b)
    b.stop(Status.INVALID)
    board.set(flying(mission_current_seq=0, mission_reached=(1, 2, 3)))  # e.g. the autopilot reset it
    board.tick(MonitorMission())
    assert board.get("progress") == Progress(2, 3, 4, (), (1, 2))


def test_px4_reports_a_waypoint_with_a_photo_by_the_photo_item(board):
    # PoIs at 1, 3, 5, each followed by a photo item (2, 4, 6), LAND at 7: PX4 sends ITEM_REACHED 2, 4, 6.
    plan = MissionPlan(tuple(MissionItem(16) for _ in range(8)), (1, 3, 5), 7, False)
    board.put("mission_plan", plan)
    board.set(flying(mission_current_seq=7, mission_reached=(0, 2, 4, 6)))
    assert board.tick(MonitorMission()) == Status.SUCCESS
    assert board.get("progress") == Progress(3, 3, 7, (), (1, 2, 3))


def test_a_plan_ending_on_a_waypoint_lasts_until_that_waypoint_is_reached(board):
    plan = MissionPlan(tuple(MissionItem(16) for _ in range(4)), (2, 3), 3, True, lands=False)
    board.put("mission_plan", plan)
    b = MonitorMission()
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2)))
    assert board.tick(b) == Status.RUNNING  # flying to the last PoI
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2, 3)))
    assert board.tick(b) == Status.SUCCESS and board.get("progress").pois_reached == 2


def test_px4s_mission_complete_state_ends_a_plan_that_does_not_land(board):
    plan = MissionPlan(tuple(MissionItem(16) for _ in range(3)), (1, 2), 2, False, lands=False)
    board.put("mission_plan", plan)
    board.set(flying(mission_current_seq=2, mission_reached=(1,), mission_state=5))
    assert board.tick(MonitorMission()) == Status.SUCCESS


def test_a_mission_current_beyond_the_plan_is_no_progress(board):
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=65535))  # PX4 right after MISSION_START (seen on SITL)
    b = MonitorMission()
    assert board.tick(b) == Status.RUNNING
    assert board.get("progress").pois_reached == 0
    board.set(flying(mission_current_seq=3, mission_reached=(2,)))
    assert board.tick(b) == Status.RUNNING and board.get("progress").pois_reached == 1


def test_back_from_an_outage_to_a_vehicle_disarmed_fails_rather_than_waiting_for_ever(board):
    # The link lost mid-mission; meanwhile the autopilot's failsafe landed and disarmed it (or it rebooted in
    # the air). The link-lost branch halted this leaf; back, the first heartbeat shows it disarmed.
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2)))
    b = MonitorMission()
    assert board.tick(b) == Status.RUNNING
    b.stop(Status.INVALID)  # the link-lost branch holds the tree
    board.set(flying(mission_current_seq=0, armed=False, alt_rel_m=0.0, landed_state=1, mode="STABILIZE"))
    assert board.tick(b) == Status.FAILURE
    assert "disarmed" in b.feedback_message


def test_after_a_change_in_flight_it_counts_the_flight_s_pois_as_the_summary_does(board, caplog):
    """Issue 31: the console said "10/10 PoIs reached" where the summary and the live view said 11/11."""
    import logging

    from executive.mission.changes import ChangeRecord, MissionChanges
    from executive.tree.run_result import pois_accounted
    caplog.set_level(logging.INFO, logger="bt_exec.behaviours")
    # Ten PoIs, 1-8 reached; PoI 11 added: the new plan flies 9, 11 and 10 (seq 2, 3, 4).
    changes = MissionChanges((9, 11, 10), done=tuple(range(1, 9)), added=(11,),
                             history=(ChangeRecord(60.0, "request 1: add 1 PoI", 14, 6, 3, 2),))
    board.put("mission_plan", PLAN)
    board.put("mission_changes", changes)
    board.set(flying(mission_current_seq=3, mission_reached=(2,)))
    b = MonitorMission()
    assert board.tick(b) == Status.RUNNING
    assert b.feedback_message == "9/11 PoIs reached" and "9/11 PoIs reached" in caplog.text
    board.set(flying(mission_current_seq=5, mission_reached=(2, 3, 4)))
    assert board.tick(b) == Status.SUCCESS
    assert "11/11 PoIs reached" in caplog.text and b.feedback_message == "final item under way, 11/11 PoIs reached"

    class _Mission:
        done_before = ()
    total, reached, _, _ = pois_accounted(board.get("progress"), None, changes, _Mission(), None)
    assert (reached, total) == (11, 11)


def test_without_a_change_it_counts_the_plan_s_pois(board, caplog):
    import logging

    from executive.mission.changes import MissionChanges
    caplog.set_level(logging.INFO, logger="bt_exec.behaviours")
    board.put("mission_plan", PLAN)
    board.put("mission_changes", MissionChanges((1, 2, 3)))  # ChangeMission's record before any change
    board.set(flying(mission_current_seq=3, mission_reached=(2,)))
    b = MonitorMission()
    board.tick(b)
    assert b.feedback_message == "1/3 PoIs reached" and "1/3 PoIs reached" in caplog.text



def test_while_changemissions_new_mission_is_on_board_what_the_autopilot_says_is_not_read_with_this_plan(board):
    # A change in flight: a 7-item mission accepted and being read back, the plan not yet swapped. Its item 5 is
    # current, which is this 6-item plan's final item: read with this plan the mission would end (seen with a
    # waypoint of the new mission reached at once, inside the swap's window).
    board.put("mission_plan", PLAN)
    board.set(flying(mission_current_seq=2))
    b = MonitorMission()
    assert board.tick(b) == Status.RUNNING
    board.put("mission_swapping", True)
    board.set(flying(mission_current_seq=5, mission_reached=(2, 3, 4)))
    assert board.tick(b) == Status.RUNNING and board.get("progress") == Progress(0, 3, 2, (), ())
    board.set(flying(mission_current_seq=5, armed=False))
    assert board.tick(b) == Status.FAILURE  # a disarm is a disarm, whatever mission is on board
    b = MonitorMission()  # the swap undone: the old mission, this plan, on board again
    board.put("mission_swapping", False)
    board.set(flying(mission_current_seq=5, mission_reached=(2, 3, 4)))
    assert board.tick(b) == Status.SUCCESS
