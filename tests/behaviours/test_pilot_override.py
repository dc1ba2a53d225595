from pymavlink.dialects.v20 import ardupilotmega as mavlink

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


def test_a_late_copy_of_a_replaced_request_is_ours_once(board):
    """PX4 SITL under load: MISSION asked, then LOITER before MISSION was acked; MISSION showed after LOITER."""
    b = PilotOverride()
    _commanded(board, "GUIDED")
    board.set(flying(mode="GUIDED"))
    board.tick(b)
    board.vehicle.set_mode("AUTO")
    board.set(flying(mode="GUIDED", time=1))
    assert board.tick(b) == Status.FAILURE
    _commanded(board, "LOITER")  # replaces AUTO while it was still being retried
    board.set(flying(mode="LOITER", time=2))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="AUTO", time=3))
    assert board.tick(b) == Status.FAILURE
    assert board.vehicle.sent[-1] == ("set_mode", "LOITER")  # asked again
    board.vehicle.last.finish(ACCEPTED)
    board.set(flying(mode="LOITER", time=4))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="AUTO", time=5))  # twice: not a late copy
    assert board.tick(b) == Status.SUCCESS
    assert "pilot switched to AUTO" in board.get("emergency_detail")["pilot_override"]


def test_a_late_copy_of_a_timed_out_request_is_ours(board):
    from executive.mavlink.commands import CommandResult
    b = PilotOverride()
    _commanded(board, "LOITER")
    board.set(flying(mode="LOITER"))
    board.tick(b)
    req = board.vehicle.set_mode("AUTO")
    board.set(flying(mode="LOITER", time=1))
    board.tick(b)
    req.finish(CommandResult.TIMEOUT)
    board.set(flying(mode="LOITER", time=5))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="AUTO", time=6))
    assert board.tick(b) == Status.FAILURE
    # Nothing asked since: AUTO is what the executive last asked for, never LOITER again behind its back.
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO")
    board.set(flying(mode="AUTO", time=30))
    assert board.tick(b) == Status.FAILURE


def test_an_emergency_land_halted_by_a_link_outage_and_shown_after_is_ours(board):
    """Campaign seed 7, flights 98 and 759: battery critical, LandNow's LAND pending when the link dropped (the
    leaf halted, its request cancelled); back, the HEARTBEAT showed LAND. Asking AUTO again then flew the
    mission on at 6 % (critical_lands)."""
    b = PilotOverride()
    _commanded(board, "AUTO")
    board.set(flying(mode="AUTO"))
    board.tick(b)
    land = board.vehicle.set_mode("LAND")
    board.set(flying(mode="AUTO", time=1))
    assert board.tick(b) == Status.FAILURE
    land.cancel()  # the emergency branch halted by LinkLost
    board.set(flying(mode="LAND", time=2))
    assert board.tick(b) == Status.FAILURE
    assert ("set_mode", "AUTO") not in board.vehicle.sent[1:]
    board.set(flying(mode="LAND", time=20))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(mode="LOITER", time=21))  # then a pilot: an override
    assert board.tick(b) == Status.SUCCESS


def test_the_mode_of_an_old_unconfirmed_request_is_an_override(board):
    from executive.mavlink.commands import CommandResult
    b = PilotOverride()
    _commanded(board, "LOITER")
    board.set(flying(mode="LOITER"))
    board.tick(b)
    req = board.vehicle.set_mode("AUTO")
    board.set(flying(mode="LOITER", time=1))
    board.tick(b)
    req.finish(CommandResult.TIMEOUT)
    board.set(flying(mode="LOITER", time=2))
    board.tick(b)
    board.set(flying(mode="AUTO", time=2 + 5.0))  # MODE_SETTLE_S after the request ended
    assert board.tick(b) == Status.SUCCESS
    assert [m for m in board.vehicle.sent if m[0] == "set_mode"][-1] == ("set_mode", "AUTO")  # nothing asked again


def test_link_down_is_not_an_override(board):
    b = PilotOverride()
    _commanded(board, "AUTO")
    board.set(flying(mode="LOITER", link_ok=False))
    assert board.tick(b) == Status.FAILURE


# -- PX4 leaves AUTO.MISSION by itself at the end of a mission ------------------------
def _px4_flying_the_survey():
    from executive.mavlink.mission_items import MissionItem
    from executive.mission.types import MissionPlan
    from tests.fakes import Autopilot, Board, FakeVehicle
    board = Board(FakeVehicle(Autopilot.PX4))
    items = tuple(MissionItem(16) for _ in range(12)) + (MissionItem(20),)
    board.put("mission_plan", MissionPlan(items, tuple(range(1, 11)), end_seq=12, home_slot=False))
    _commanded(board, "MISSION")
    b = PilotOverride()
    board.set(flying(mode="MISSION", mav_autopilot=mavlink.MAV_AUTOPILOT_PX4, mission_current_seq=5))
    assert board.tick(b) == Status.FAILURE
    return board, b


def test_px4s_rtl_at_the_missions_own_rtl_item_is_not_an_override():
    board, b = _px4_flying_the_survey()
    board.update(mode="RTL", mission_current_seq=12, time=1)
    assert board.tick(b) == Status.FAILURE
    board.update(mode="RTL", time=30)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()
    assert board.vehicle.relinquished_reason is None


def test_px4s_rtl_may_show_before_mission_current_does():
    board, b = _px4_flying_the_survey()
    board.update(mode="RTL", mission_current_seq=11, time=1)  # HEARTBEAT first, MISSION_CURRENT a second later
    assert board.tick(b) == Status.FAILURE
    board.update(mode="RTL", mission_current_seq=12, time=2)
    assert board.tick(b) == Status.FAILURE
    board.update(time=10)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()


def test_px4s_loiter_after_a_complete_mission_is_the_missions_own():
    board, b = _px4_flying_the_survey()
    board.update(mode="LOITER", mission_current_seq=12, mission_state=5, time=1)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()


def test_px4_switched_to_rtl_mid_mission_is_taken_over_after_the_grace():
    board, b = _px4_flying_the_survey()
    board.update(mode="RTL", mission_current_seq=6, time=1)
    assert board.tick(b) == Status.FAILURE  # it may be the mission's end, not yet known
    board.update(time=4.5)
    assert board.tick(b) == Status.SUCCESS
    assert "switched to RTL" in board.get("emergency_detail")["pilot_override"]


def test_px4_a_pilot_mode_at_the_end_is_still_an_override():
    board, b = _px4_flying_the_survey()
    board.update(mode="POSCTL", mission_current_seq=12, time=1)
    assert board.tick(b) == Status.SUCCESS


def test_ardupilot_stays_in_auto_for_its_rtl_item_so_rtl_is_an_override(board):
    from executive.mavlink.mission_items import MissionItem
    from executive.mission.types import MissionPlan
    board.put("mission_plan", MissionPlan(tuple(MissionItem(16) for _ in range(4)), (2,), end_seq=3,
                                          home_slot=True))
    b = PilotOverride()
    _commanded(board, "AUTO")
    board.set(flying(mode="AUTO", mission_current_seq=3))
    board.tick(b)
    board.set(flying(mode="RTL", mission_current_seq=3, time=1))
    assert board.tick(b) == Status.SUCCESS


def test_px4s_own_loiter_first_heard_as_landing_is_confirmed_is_not_an_override():
    # Seen on CI: the mission completes (MISSION_CURRENT), EndMission commands LAND, and PX4's HEARTBEAT
    # showing AUTO.LOITER (the mission's own end) arrives in the same tick as LAND's second ack.
    board, b = _px4_flying_the_survey()
    land = board.vehicle.set_mode("LAND")
    board.update(mission_current_seq=12, mission_state=5, time=1)
    assert board.tick(b) == Status.FAILURE
    land.finish(ACCEPTED)
    board.update(mode="LOITER", time=1.1)
    assert board.tick(b) == Status.FAILURE and board.get("emergency") == ()
    board.update(mode="LAND", time=1.5)
    assert board.tick(b) == Status.FAILURE
    board.update(mode="LOITER", time=2.0)  # out of LAND once LAND had shown: taken over
    assert board.tick(b) == Status.SUCCESS


def test_px4s_own_loiter_that_never_gives_way_to_the_commanded_land_is_an_override():
    board, b = _px4_flying_the_survey()
    board.update(mode="LOITER", mission_current_seq=12, mission_state=5, time=1)
    assert board.tick(b) == Status.FAILURE
    _commanded(board, "LAND")
    board.update(time=1.1)
    assert board.tick(b) == Status.FAILURE
    board.update(time=7)
    assert board.tick(b) == Status.SUCCESS
