from behaviours import StartMission
from executive.mavlink.commands import CommandResult
from tests.fakes import ACCEPTED, DENIED, FAILED, TEMP_REJECTED, TIMEOUT, Autopilot, Board, FakeVehicle, Status

UNSUPPORTED = CommandResult.UNSUPPORTED


def _armed(board):
    board.update(armed=True, mode="GUIDED")


def test_auto_then_mission_start(board):
    _armed(board)
    b = StartMission()
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "AUTO")]
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.RUNNING
    assert board.vehicle.sent == [("set_mode", "AUTO"), ("start_mission",)]
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_refused_auto_fails_without_start(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(UNSUPPORTED)
    assert board.tick(b) == Status.FAILURE
    assert "AUTO refused: UNSUPPORTED" in b.feedback_message
    assert ("start_mission",) not in board.vehicle.sent


def test_a_failed_answer_is_asked_again_twice_then_it_fails_without_start(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    for n in range(3):  # each answered FAILED, each next asked 0.6 s later
        board.vehicle.last.finish(FAILED)
        board.update(time=0.6 * (n + 1))
        status = board.tick(b)
    assert status == Status.FAILURE and "AUTO refused: FAILED" in b.feedback_message
    assert board.vehicle.sent == [("set_mode", "AUTO")] * 3 and ("start_mission",) not in board.vehicle.sent


def test_a_mission_start_answered_with_an_unknown_result_once_is_asked_again_and_starts(board):
    # Campaign seed 7: 21 flights ended "MISSION_START refused: FAILED" at a COMMAND_ACK result 42 (odd_ack), taken
    # as FAILED, with the vehicle armed on the ground.
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(FAILED)
    board.update(time=0.6)
    assert board.tick(b) == Status.RUNNING and board.vehicle.sent.count(("start_mission",)) == 2
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_unanswered_start_fails(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(TIMEOUT)
    assert board.tick(b) == Status.FAILURE
    assert "MISSION_START refused: TIMEOUT" in b.feedback_message


def test_heartbeat_lag_is_not_a_disarm_but_a_disarm_on_the_ground_is_armed_again(board):
    b = StartMission()
    assert board.tick(b) == Status.RUNNING  # not armed in the heartbeat yet: fine
    board.update(armed=True)
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)  # AUTO
    board.tick(b)
    board.update(armed=False, time=10.0)  # ArduCopter's idle disarm before MISSION_START got through
    assert board.tick(b) == Status.RUNNING
    assert "disarmed before the mission started" in b.feedback_message and "arming again (1 of 2)" in \
        b.feedback_message
    assert board.vehicle.sent[-1] == ("set_mode", "GUIDED")  # ArduCopter arms in GUIDED, not in AUTO
    for _ in range(3):  # GUIDED, ARM, AUTO accepted
        board.vehicle.last.finish(ACCEPTED)
        board.tick(b)
    assert board.vehicle.sent[-4:] == [("set_mode", "GUIDED"), ("arm",), ("set_mode", "AUTO"),
                                       ("start_mission",)]
    board.update(armed=True)
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS and b.feedback_message == "mission started (armed again 1x)"


def test_armed_again_twice_at_most(board):
    b = StartMission()
    board.update(armed=True)
    board.tick(b)
    for rearm in range(2):
        board.update(armed=False)
        assert board.tick(b) == Status.RUNNING and f"arming again ({rearm + 1} of 2)" in b.feedback_message
        board.vehicle.last.finish(ACCEPTED)  # GUIDED
        board.tick(b)
        board.vehicle.last.finish(ACCEPTED)  # armed
        board.tick(b)
        board.update(armed=True)  # the HEARTBEAT shows it
        board.tick(b)
    board.update(armed=False)
    assert board.tick(b) == Status.FAILURE and "after arming again 2 times" in b.feedback_message
    assert board.vehicle.sent.count(("arm",)) == 2


def test_a_disarm_in_the_air_is_never_armed_again(board):
    b = StartMission()
    board.update(armed=True, landed_state=2, alt_rel_m=12.0)  # MAV_LANDED_STATE_IN_AIR
    board.tick(b)
    board.update(armed=False)
    assert board.tick(b) == Status.FAILURE and "not on the ground" in b.feedback_message
    assert ("arm",) not in board.vehicle.sent


def test_timeout(board):
    _armed(board)
    b = StartMission(timeout_s=3)
    board.tick(b)
    board.update(time=4.0)
    assert board.tick(b) == Status.FAILURE


def test_terminate_cancels(board):
    _armed(board)
    b = StartMission()
    board.tick(b)
    req = board.vehicle.last
    b.stop(Status.INVALID)
    assert req.cancelled


def test_a_mission_start_refused_while_the_heartbeat_never_showed_the_arming_is_a_disarm_armed_again(board):
    # CI, serial garbage at speed-up 20: ArduCopter's idle disarm came before MISSION_START, and no HEARTBEAT
    # had shown the arming; the flight ended "MISSION_START refused: FAILED" with nothing flown.
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)  # AUTO
    board.tick(b)
    board.vehicle.last.finish(FAILED)  # MISSION_START
    board.update(time=0.6)
    assert board.tick(b) == Status.RUNNING and "arming again (1 of 2)" in b.feedback_message
    assert "DISARM_DELAY" in b.feedback_message and board.vehicle.sent[-1] == ("set_mode", "GUIDED")
    for _ in range(3):  # GUIDED, ARM, AUTO accepted
        board.vehicle.last.finish(ACCEPTED)
        board.tick(b)
    board.update(armed=True)
    board.vehicle.last.finish(ACCEPTED)  # MISSION_START
    assert board.tick(b) == Status.SUCCESS and b.feedback_message == "mission started (armed again 1x)"


def test_px4s_denied_start_while_disarmed_is_armed_again_and_a_third_disarm_fails():
    board = Board(FakeVehicle(Autopilot.PX4))
    b = StartMission()
    board.tick(b)
    for rearm in range(2):
        board.vehicle.last.finish(ACCEPTED)  # MISSION mode
        board.tick(b)
        board.vehicle.last.finish(DENIED)  # MISSION_START, disarmed
        board.update(time=board.get("telemetry").time + 0.2)  # a HEARTBEAT since MISSION_START: disarmed
        assert board.tick(b) == Status.RUNNING and f"arming again ({rearm + 1} of 2)" in b.feedback_message
        board.vehicle.last.finish(ACCEPTED)  # the arming mode
        board.tick(b)
        board.vehicle.last.finish(ACCEPTED)  # armed
        board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(DENIED)
    board.update(time=board.get("telemetry").time + 0.2)
    assert board.tick(b) == Status.FAILURE and "after arming again 2 times" in b.feedback_message
    assert board.vehicle.sent.count(("arm",)) == 2


def test_a_mission_start_refused_for_now_is_asked_again_soon(board):
    # Found by a fault campaign (seed 1, flight 3): MISSION_START answered TEMPORARILY_REJECTED once ended the run
    # "aborted" with the vehicle armed on the ground, although MAV_RESULT says to retry later.
    _armed(board)
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)
    board.tick(b)
    board.vehicle.last.finish(TEMP_REJECTED)
    assert board.tick(b) == Status.RUNNING and "MISSION_START refused for now" in b.feedback_message
    assert board.vehicle.sent.count(("start_mission",)) == 1  # not at once: 0.5 s later
    board.update(time=0.6)
    assert board.tick(b) == Status.RUNNING and board.vehicle.sent.count(("start_mission",)) == 2
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_a_mode_refused_for_now_until_the_timeout_fails_saying_so(board):
    _armed(board)
    b = StartMission(timeout_s=2)
    for step in range(4):  # 0, 0.6, 1.2, 1.8 s: each answered TEMPORARILY_REJECTED, each asked again
        board.update(time=0.6 * step)
        board.tick(b)
        if not board.vehicle.last.finished:
            board.vehicle.last.finish(TEMP_REJECTED)
    board.update(time=2.5)
    assert board.tick(b) == Status.FAILURE
    assert "AUTO refused: TEMPORARILY_REJECTED (for 2 s)" in b.feedback_message
    assert ("start_mission",) not in board.vehicle.sent


def test_arming_again_goes_on_where_a_later_heartbeat_shows_it_done_its_acks_lost():
    # PX4 SITL, 4 times faster than the wall on a loaded machine, disarmed itself (COM_DISARM_PRFLT) before the
    # mission mode was set; armed again, its HEARTBEAT showed LOITER and armed while no COMMAND_ACK came for 8 s,
    # and the flight aborted "arming again refused: TIMEOUT".
    board = Board(FakeVehicle(Autopilot.PX4))
    b = StartMission()
    board.update(armed=True, mode="LOITER")
    board.tick(b)
    board.update(armed=False, time=1.0)
    assert board.tick(b) == Status.RUNNING and "arming again (1 of 2)" in b.feedback_message
    assert board.vehicle.sent[-1] == ("set_mode", "LOITER")
    board.update(time=1.5, heartbeat_age_s=0.2)  # LOITER still, in a HEARTBEAT after the command
    board.tick(b)
    assert board.vehicle.sent[-1] == ("arm",)
    board.update(time=2.0, armed=True, heartbeat_age_s=0.1)
    board.tick(b)
    assert board.vehicle.sent[-1] == ("set_mode", "MISSION")
    board.update(time=2.5, mode="MISSION", heartbeat_age_s=0.1)
    board.tick(b)
    assert board.vehicle.sent[-1] == ("start_mission",)  # MISSION_START's answer alone says it started
    # Each mode shown, its ack lost, is the commanded one (campaign seed 1, flight 140: GUIDED and AUTO so, no
    # mode was ever commanded, and ArduCopter's EKF failsafe LAND went unseen by PilotOverride).
    assert board.vehicle.mode_state() == ("MISSION", None)
    assert board.tick(b) == Status.RUNNING
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS


def test_a_mission_start_refused_before_any_heartbeat_since_is_no_disarm_until_one_says_so(board):
    # Campaign seed 1, flight 205 (late:0.36, ack:MISSION_START=42): armed, AUTO accepted, MISSION_START answered
    # 42 (taken as FAILED); the last HEARTBEAT (disarmed) had come before the arming. Taken for a disarm, GUIDED and
    # an arming were sent while the MISSION_START asked again had started the mission (2 MISSION_STARTs accepted).
    b = StartMission()
    board.tick(b)
    board.vehicle.last.finish(ACCEPTED)  # AUTO
    board.update(time=0.1)
    board.tick(b)
    assert board.vehicle.sent[-1] == ("start_mission",)
    board.vehicle.last.finish(FAILED)
    board.update(time=0.7, heartbeat_age_s=0.8)  # the last HEARTBEAT came at -0.1 s
    assert board.tick(b) == Status.RUNNING and "arming again" not in b.feedback_message
    assert board.vehicle.sent.count(("start_mission",)) == 2  # asked again, as any FAILED
    board.vehicle.last.finish(ACCEPTED)
    assert board.tick(b) == Status.SUCCESS
    assert ("arm",) not in board.vehicle.sent and ("set_mode", "GUIDED") not in board.vehicle.sent


def test_px4s_denied_start_before_any_heartbeat_since_waits_for_one_to_say_whether_it_is_armed():
    for armed in (True, False):
        board = Board(FakeVehicle(Autopilot.PX4))
        b = StartMission()
        board.tick(b)
        board.vehicle.last.finish(ACCEPTED)  # MISSION mode
        board.update(time=0.1)
        board.tick(b)
        board.vehicle.last.finish(DENIED)
        board.update(time=0.5, heartbeat_age_s=0.6)
        assert board.tick(b) == Status.RUNNING and "waiting for a HEARTBEAT" in b.feedback_message
        assert board.vehicle.sent.count(("start_mission",)) == 1
        board.update(time=0.6, heartbeat_age_s=0.0, armed=armed)
        assert board.tick(b) == Status.RUNNING
        if armed:  # asked again
            assert board.vehicle.sent[-1] == ("start_mission",) and board.vehicle.sent.count(("start_mission",)) == 2
            board.vehicle.last.finish(ACCEPTED)
            assert board.tick(b) == Status.SUCCESS
        else:
            assert "arming again (1 of 2)" in b.feedback_message
