"""ChangeMission on the fake blackboard: each request answered once, the mission changed in the air as the
autopilot is told, and nothing sent for a refusal."""

from __future__ import annotations

import math

import pytest

from behaviours import ChangeMission, MonitorMission
from executive.autopilots.registry import flavour_for
from executive.autopilots.storage import stored_form
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.changes import initial
from executive.mission.fence import Geofence
from executive.mission.pois import PoiSource
from executive.mission.progress import Progress
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.types import EndAction, Poi
from executive.tree.blackboard import MissionContext
from executive.tree.requests import ChangeRequest, RequestInbox, RequestKind, Verdict
from tests.fakes import FAILED, HOME, Autopilot, Board, FakeVehicle, Status, flying


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north / 111_195.0, HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


POIS = [Poi(*_east(100 * k, 50)) for k in range(1, 5)]


def _flying_survey(board: Board, charge: float = 90.0, fence: Geofence | None = None, **telemetry) -> ChangeMission:
    """A planned, built, uploaded mission of four PoIs flying (ArduPilot: PoIs at seqs 2-5), ChangeMission on it."""
    ordered, route = plan_pois(POIS, HOME, RouteParameters(altitude_m=30), home=HOME)
    plan = build_mission(ordered, BuildParameters(altitude_m=30), Autopilot.ARDUPILOT, HOME, HOME)
    board.put("pois", ordered)  # PlanRoute's: in flight order
    board.put("route", route)
    board.put("mission_plan", plan)
    board.put("mission", MissionContext("m", PoiSource(inline=()), geofence=fence or Geofence()))
    board.put("progress", Progress(1, 4, 3, (), (1,)))
    board.set(flying(mission_current_seq=3, battery_remaining_pct=charge, lat_deg=_east(150, 50)[0],
                     lon_deg=_east(150, 50)[1], **telemetry))
    leaf = ChangeMission()
    assert board.tick(leaf) == Status.RUNNING
    return leaf


def _read_back(items):
    """What ArduCopter gives back of ``items`` (executive.autopilots.storage)."""
    storage = flavour_for(Autopilot.ARDUPILOT).storage
    return [stored_form(it, storage) for it in items]


def _ask(board: Board, inbox: RequestInbox, kind: RequestKind, **fields):
    req = inbox.submit(kind, "test", **fields)
    board.put("requests", (req,))
    return req


def test_added_pois_are_planned_with_those_left_uploaded_read_back_and_the_vehicle_sent_on():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80), name="smoke"),))
    board.tick(leaf)
    upload = board.vehicle.transfers[-1]
    assert board.vehicle.sent[-1][0] == "upload" and req.pending
    new_items = upload.items
    upload.finish()
    board.tick(leaf)  # read back
    board.vehicle.transfers[-1].finish(items=_read_back(new_items))
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_current", 2)  # the first waypoint after the take-off
    assert req.pending  # until MISSION_CURRENT shows it
    board.update(mission_current_seq=2, time=1.0)
    board.tick(leaf)
    assert req.verdict is Verdict.ACCEPTED and req.reason.startswith("mission changed: PoIs ")
    changes = board.get("mission_changes")
    assert changes.added == (5,) and changes.done == (1,) and sorted(changes.ids) == [2, 3, 4, 5]
    assert len(board.get("mission_plan").poi_seqs) == 4 and board.get("progress") == Progress(0, 4, None)
    assert ("mission_replaced",) in board.vehicle.sent
    assert not [s for s in board.vehicle.sent if s[0] in ("arm", "start_mission")]


def test_the_new_missions_items_reported_before_the_plan_is_swapped_are_not_read_as_the_old_plans():
    # Uploaded and being read back, the new mission's item at the old plan's final seq is current (its first
    # waypoint reached at once): read with the old plan that was "the final item", the change was refused with
    # the new mission left on board and the old plan on the blackboard (seen on the stepped fleet).
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    old = board.get("mission_plan")
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80), name="smoke"),))
    board.tick(leaf)
    upload = board.vehicle.transfers[-1]
    new_items = upload.items
    assert board.get("mission_swapping") is False  # the upload under way: the old mission's items still
    upload.finish()
    board.tick(leaf)  # read back
    assert board.get("mission_swapping") is True
    board.update(mission_current_seq=old.end_seq, time=0.6)  # the new mission's item of that seq current
    board.tick(leaf)
    assert req.pending and not board.vehicle.transfers[-1].cancelled
    board.vehicle.transfers[-1].finish(items=_read_back(new_items))
    board.tick(leaf)
    board.update(mission_current_seq=2, time=1.0)
    board.tick(leaf)
    assert req.verdict is Verdict.ACCEPTED and len(board.get("mission_plan").items) == len(new_items)
    assert board.get("mission_swapping") is False


def test_an_add_that_the_charge_left_cannot_fly_is_refused_with_the_numbers_and_nothing_sent():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board, charge=30.0)
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(4000)),))
    board.tick(leaf)
    assert req.verdict is Verdict.REFUSED
    assert req.reason.startswith("not enough battery: the rest of the route would need about") and \
        "30 % left less the 30 % reserve is 0 %" in req.reason, req.reason  # 5 % above BatteryLow's 25
    assert [s for s in board.vehicle.sent if s[0] != "parameter"] == []
    changes = board.get("mission_changes")
    assert changes.history == () and [p.lon for p in changes.refused] == [_east(4000)[1]]  # kept, not flown


def test_an_added_poi_outside_the_missions_fence_is_refused_with_checks_reason_and_nothing_sent():
    from executive.mission.fence import FenceShape
    zone = FenceShape(False, center=_east(300, 300), radius_m=50.0, where="m.yaml:12:18")
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board, fence=Geofence((zone,), max_distance_m=800.0, max_altitude_m=120.0))
    far, high, inside = Poi(*_east(-831), where="api"), Poi(*_east(250, -80), alt=150.0), Poi(*zone.center)
    for poi, said in ((far, f"PoI 5 at {far.lat:.7f}, {far.lon:.7f} is 831 m from home, beyond max_distance_m 800 m"),
                      (high, "PoI 5: altitude 150 m is above the geofence ceiling max_altitude_m 120 m"),
                      (inside, f"PoI 5 at {inside.lat:.7f}, {inside.lon:.7f} is inside the exclusion circle of "
                               f"50 m at m.yaml:12:18")):
        req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(poi,))
        board.tick(leaf)
        assert req.verdict is Verdict.REFUSED and req.reason == said, req.reason
    assert [s for s in board.vehicle.sent if s[0] != "parameter"] == []
    assert board.get("mission_changes").refused == (far, high, inside)


def test_the_packs_rate_is_measured_on_the_autopilots_clock_not_the_machines():
    # At --speedup 5, after a pause, an 869 m route (about 25 % of the pack) was refused as 128 %: the charge
    # drained in 300 of the simulator's seconds was divided by the 60 the machine had counted.
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board, charge=90.0, autopilot_time_s=100.0, time=5.0)
    board.update(time=65.0, autopilot_time_s=400.0, battery_remaining_pct=65.0)  # 25 % in 300 s: 20 min a pack
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80), name="smoke"),))
    board.tick(leaf)
    assert req.pending and board.vehicle.sent[-1][0] == "upload", req.reason  # fits: nothing refused


def test_without_the_autopilots_time_the_packs_rate_is_measured_on_the_executives_clock():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board, charge=90.0, time=5.0)
    board.update(time=65.0, battery_remaining_pct=65.0)  # 25 % in 60 s: 4 min a pack
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80), name="smoke"),))
    board.tick(leaf)
    assert req.verdict is Verdict.REFUSED and "not enough battery" in req.reason, req.reason


def test_a_skip_is_taken_even_where_the_charge_cannot_fly_the_rest():
    # Seed 7, fleet mission 173: bravo, short of charge for the band handed to it, refused to skip the PoIs its
    # owner flew on: both flew that band. A skip only takes work off; an add is still refused so.
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board, charge=30.0)
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(4000)),))
    board.tick(leaf)
    assert req.verdict is Verdict.REFUSED and "not enough battery" in req.reason, req.reason
    req = _ask(board, inbox, RequestKind.SKIP, poi=3)
    board.tick(leaf)
    assert req.pending and board.vehicle.sent[-1][0] == "upload", req.reason


def test_a_skip_names_what_it_cannot_skip():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    for poi, said in ((1, "PoI 1 is reached already"), (9, "no PoI 9 in this flight (PoIs left: ")):
        req = _ask(board, inbox, RequestKind.SKIP, poi=poi)
        board.tick(leaf)
        assert req.verdict is Verdict.REFUSED and req.reason.startswith(said), req.reason
    assert board.vehicle.sent == []


def _upload_refused(board: Board) -> tuple[ChangeMission, ChangeRequest]:
    """PoI 3 skipped, and the new mission refused (NO_SPACE): the old one is going up again."""
    leaf = _flying_survey(board)
    req = _ask(board, RequestInbox(), RequestKind.SKIP, poi=3)
    board.tick(leaf)
    board.vehicle.transfers[-1].finish("no_space")
    board.tick(leaf)
    return leaf, req


def test_a_failed_upload_puts_the_old_mission_back_and_the_request_says_so():
    board = Board()
    leaf, req = _upload_refused(board)
    old = board.get("mission_plan")
    restore = board.vehicle.transfers[-1]
    assert list(restore.items) == list(old.items)
    restore.finish()
    board.tick(leaf)
    board.vehicle.transfers[-1].finish(items=_read_back(old.items))
    board.tick(leaf)
    assert req.verdict is Verdict.REFUSED and "the mission flying before was put back" in req.reason
    assert board.vehicle.sent[-1] == ("set_current", 3) and board.get("mission_plan") is old


def test_pause_and_resume_switch_modes_until_the_heartbeat_shows_them():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    pause = _ask(board, inbox, RequestKind.PAUSE)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "BRAKE")
    board.vehicle.last.finish()
    board.update(mode="BRAKE", time=0.5)
    board.tick(leaf)
    assert pause.verdict is Verdict.ACCEPTED and pause.reason == "BRAKE shown"
    resume = _ask(board, inbox, RequestKind.RESUME)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO")
    board.vehicle.last.finish(FAILED)
    board.update(time=3.0)
    board.tick(leaf)  # refused: asked again
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO") and resume.pending
    board.vehicle.last.finish()
    board.update(mode="AUTO", time=3.5)
    board.tick(leaf)
    assert resume.verdict is Verdict.ACCEPTED


def test_an_abort_is_success_once_its_mode_shows():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _ask(board, inbox, RequestKind.ABORT, action=EndAction.LAND)
    assert board.tick(leaf) == Status.RUNNING and board.vehicle.sent[-1] == ("set_mode", "LAND")
    board.vehicle.last.finish()
    board.update(mode="LAND", time=0.4)
    assert board.tick(leaf) == Status.SUCCESS


def test_halted_mid_change_the_request_is_refused_and_the_transfer_cancelled():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    req = _ask(board, inbox, RequestKind.SKIP, poi=4)
    board.tick(leaf)
    leaf.stop(Status.INVALID)
    assert req.verdict is Verdict.REFUSED and "interrupted" in req.reason
    assert board.vehicle.transfers[-1].cancelled


def test_replan_off_refuses_adds_and_skips():
    board, inbox = Board(), RequestInbox()
    _flying_survey(board)
    leaf = ChangeMission(replan="off")
    board.tick(leaf)
    req = _ask(board, inbox, RequestKind.SKIP, poi=2)
    board.tick(leaf)
    assert req.reason == "this mission does not plan again in flight (replan: off)"


def test_monitor_mission_takes_the_new_plan_and_never_forgets_a_poi_reached():
    board = Board()
    ordered, route = plan_pois(POIS, HOME, RouteParameters(altitude_m=30), home=HOME)
    plan = build_mission(ordered, BuildParameters(altitude_m=30), Autopilot.ARDUPILOT, HOME, HOME)
    board.put("mission_plan", plan)
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2)))
    monitor = MonitorMission()
    board.tick(monitor)
    assert board.get("progress").reached == (1,)
    board.set(flying(mission_current_seq=None, mission_reached=()))  # an upload forgot what was heard
    board.tick(monitor)
    assert board.get("progress").reached == (1,)
    new = build_mission(ordered[1:], BuildParameters(altitude_m=30), Autopilot.ARDUPILOT, HOME, HOME)
    board.put("mission_plan", new)
    board.put("progress", Progress(0, 3, None))
    board.set(flying(mission_current_seq=2, mission_reached=()))
    board.tick(monitor)
    assert board.get("progress") == Progress(0, 3, 2, (), ())
    assert initial(plan, ordered, route, None).ids == tuple(i + 1 for i in route.order)


def test_where_the_route_reorders_the_pois_each_keeps_its_number_with_its_own_place():
    # Read as far, near, mid, flown far, mid, near: the record pairs each waypoint's number with that PoI's place.
    # It took the places through the order twice, so a change in flight could fly one PoI twice and another never,
    # and a fleet's coordinator took PoIs nobody flew for reached (fleet campaign seed 7, mission 10).
    pois = [Poi(*_east(300, 50), name="far"), Poi(*_east(100, 50), name="near"), Poi(*_east(200, 50), name="mid")]
    ordered, route = plan_pois(pois, HOME, RouteParameters(altitude_m=30), home=HOME)
    assert route.order != (0, 1, 2)  # the planner reorders them (far, mid, near)
    board = Board()
    board.put("pois", ordered)
    board.put("route", route)
    board.put("mission_plan", build_mission(ordered, BuildParameters(altitude_m=30), Autopilot.ARDUPILOT, HOME,
                                            HOME))
    board.put("mission", MissionContext("m", PoiSource(inline=()), geofence=Geofence()))
    board.set(flying(mission_current_seq=2, battery_remaining_pct=90.0))
    assert board.tick(ChangeMission()) == Status.RUNNING
    changes = board.get("mission_changes")
    flown = [pois[i].name for i in route.order]
    assert [p.name for p in changes.pois] == flown and [pois[n - 1].name for n in changes.ids] == flown


def test_after_the_last_poi_only_a_pause_resume_or_abort_is_taken_and_a_change_under_way_is_stopped():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    skip = _ask(board, inbox, RequestKind.SKIP, poi=4)
    board.tick(leaf)
    assert skip.pending and board.vehicle.sent[-1][0] == "upload"
    plan = board.get("mission_plan")
    board.update(mission_current_seq=plan.end_seq, time=1.0)  # the RTL item: on the way home
    assert board.tick(leaf) == Status.RUNNING
    assert skip.verdict is Verdict.REFUSED and "final item" in skip.reason and board.vehicle.transfers[-1].cancelled
    for kind, fields in ((RequestKind.ADD_POIS, {"pois": (Poi(*_east(250, -80)),)}), (RequestKind.SKIP, {"poi": 4})):
        late = _ask(board, inbox, kind, **fields)
        assert board.tick(leaf) == Status.RUNNING
        assert late.verdict is Verdict.REFUSED and late.reason.startswith(
            "every PoI is behind: the mission's final item is under way"), late.reason
    abort = _ask(board, inbox, RequestKind.ABORT, action=EndAction.LAND)
    assert board.tick(leaf) == Status.RUNNING and board.vehicle.sent[-1] == ("set_mode", "LAND")
    board.vehicle.last.finish()
    board.update(mode="LAND", time=1.5)
    assert board.tick(leaf) == Status.SUCCESS and abort.verdict is Verdict.ACCEPTED


def test_an_abort_to_the_mode_already_flying_is_taken_and_ends_the_changes():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    board.update(mode="RTL", time=1.0)  # EndMission's RTL after a plan that does not land
    abort = _ask(board, inbox, RequestKind.ABORT, action=EndAction.RTL)
    assert board.tick(leaf) == Status.SUCCESS and abort.reason == "RTL already"


def _paused_and_resumed_on_the_way_home(board: Board, shown: str, hold: str) -> str:
    """On the way home (the RTL item current, ``shown`` the mode): a pause holds in ``hold``, and the resume
    asks for the mode it returns to, which it gives back."""
    inbox = RequestInbox()
    leaf = _flying_survey(board)
    board.update(mission_current_seq=board.get("mission_plan").end_seq, mode=shown, time=1.0)
    pause = _ask(board, inbox, RequestKind.PAUSE)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", hold)
    board.vehicle.last.finish()
    board.update(mode=hold, time=1.5)
    board.tick(leaf)
    assert pause.verdict is Verdict.ACCEPTED, pause.reason
    resume = _ask(board, inbox, RequestKind.RESUME)
    board.tick(leaf)
    back = board.vehicle.sent[-1]
    assert back[0] == "set_mode"
    board.vehicle.last.finish()
    board.update(mode=back[1], time=2.0)
    assert board.tick(leaf) == Status.RUNNING and resume.verdict is Verdict.ACCEPTED, resume.reason
    return str(back[1])


def test_on_the_way_home_arducopter_holds_in_brake_and_goes_on_in_auto():
    # ArduCopter flies its mission's RTL item in AUTO: AUTO again runs it on from where the brake left it.
    assert _paused_and_resumed_on_the_way_home(Board(), "AUTO", "BRAKE") == "AUTO"


def test_on_the_way_home_px4_holds_in_loiter_and_goes_on_in_its_rtl():
    # PX4's RTL item leaves AUTO.MISSION for AUTO.RTL: the resume is AUTO.RTL, not the mission mode.
    board = Board(FakeVehicle(Autopilot.PX4))
    assert _paused_and_resumed_on_the_way_home(board, "RTL", "LOITER") == "RTL"


def test_on_the_way_home_px4_paused_before_its_heartbeat_shows_rtl_still_goes_on_in_its_rtl():
    # PX4 leaves AUTO.MISSION for AUTO.RTL at its RTL item, and its mission is finished: a HEARTBEAT (1 Hz) may still
    # say MISSION when the pause comes. A resume into AUTO.MISSION would hover there for ever ("Mission finished").
    board = Board(FakeVehicle(Autopilot.PX4))
    assert _paused_and_resumed_on_the_way_home(board, "MISSION", "LOITER") == "RTL"


def _paused(board: Board, inbox: RequestInbox, leaf: ChangeMission, at: float, **fields):
    """A pause asked at ``at`` and shown (BRAKE) half a second later: the request, answered."""
    board.update(time=at)
    pause = _ask(board, inbox, RequestKind.PAUSE, **fields)
    board.tick(leaf)
    if board.vehicle.sent and board.vehicle.sent[-1] == ("set_mode", "BRAKE") and board.get("telemetry").mode \
            != "BRAKE":
        board.vehicle.last.finish()
    board.update(mode="BRAKE", time=at + 0.5)
    board.tick(leaf)
    assert pause.verdict is Verdict.ACCEPTED, pause.reason
    return pause


def test_a_pause_with_a_lease_resumes_by_itself_once_it_runs_out():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    pause = _paused(board, inbox, leaf, 0.0, for_s=10.0)
    assert "resumes by itself in 10 s" in pause.reason
    board.put("requests", ())
    board.update(time=9.0)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "BRAKE")  # its lease runs on
    board.update(time=10.6)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO")  # nobody renewed it: the mission again
    board.vehicle.last.finish()
    board.update(mode="AUTO", time=11.0)
    assert board.tick(leaf) == Status.RUNNING and leaf.feedback_message == "lease ran out: resumed"


def test_a_leased_pause_renewed_holds_on():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0, for_s=10.0)
    for at in (6.0, 12.0, 18.0):  # each renewal before the lease runs out: a pause again, BRAKE already
        renewal = _ask(board, inbox, RequestKind.PAUSE, for_s=10.0)
        board.update(time=at)
        board.tick(leaf)
        assert renewal.verdict is Verdict.ACCEPTED and renewal.reason.startswith("BRAKE already")
    board.update(time=27.0)
    board.tick(leaf)
    assert all(sent != ("set_mode", "AUTO") for sent in board.vehicle.sent)
    board.update(time=28.6)  # 10 s after the last renewal
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO")


def test_an_operators_pause_without_a_lease_holds_and_a_lease_never_shortens_it():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0)
    _paused(board, inbox, leaf, 1.0, for_s=5.0)  # the coordinator's lease over the operator's pause
    board.put("requests", ())
    for at in (10.0, 100.0, 1000.0):
        board.update(time=at)
        board.tick(leaf)
    assert all(sent != ("set_mode", "AUTO") for sent in board.vehicle.sent)
    resume = _ask(board, inbox, RequestKind.RESUME)  # only a resume ends it
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO") and resume.pending


def test_a_lease_run_out_after_the_pilot_left_the_hold_does_nothing():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0, for_s=5.0)
    board.put("requests", ())
    board.update(mode="LOITER", time=3.0)  # the pilot's mode
    board.tick(leaf)
    sent = len(board.vehicle.sent)
    board.update(time=6.0)
    board.tick(leaf)
    assert len(board.vehicle.sent) == sent


def test_the_fleets_resume_ends_its_own_hold_and_leaves_an_operators_pause():
    # The coordinator let go of a vehicle an operator had paused: it must stay paused (the operator's word).
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0)  # the operator's
    fleet = _paused(board, inbox, leaf, 1.0, for_s=10.0, holder="fleet")
    assert "held by fleet (10 s left), operator (until resumed)" in fleet.reason
    resume = _ask(board, inbox, RequestKind.RESUME, holder="fleet")
    board.update(time=2.0)
    board.tick(leaf)
    assert resume.verdict is Verdict.ACCEPTED
    assert resume.reason == "fleet's hold ended; still paused: held by operator (until resumed)"
    assert resume.as_json()["held_by"] == ["operator"]  # what the coordinator reads: not resumed
    board.put("requests", ())
    for at in (20.0, 200.0):  # the fleet's lease gone too: nothing lapses
        board.update(time=at)
        board.tick(leaf)
    assert all(sent != ("set_mode", "AUTO") for sent in board.vehicle.sent)
    again = _ask(board, inbox, RequestKind.RESUME)  # the operator's own resume
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO") and again.pending


def test_an_operators_pause_outlives_the_fleets_lease():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0, for_s=5.0, holder="fleet")
    _paused(board, inbox, leaf, 1.0)  # an operator pauses a vehicle the fleet holds
    board.put("requests", ())
    board.update(time=30.0)  # the coordinator stopped renewing (it died): its lease runs out
    board.tick(leaf)
    assert all(sent != ("set_mode", "AUTO") for sent in board.vehicle.sent)


def test_the_operators_resume_leaves_the_fleets_hold_and_all_ends_every_hold():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0, for_s=10.0, holder="fleet")
    _paused(board, inbox, leaf, 1.0)
    plain = _ask(board, inbox, RequestKind.RESUME)
    board.update(time=2.0)
    board.tick(leaf)
    assert plain.reason == "operator's hold ended; still paused: held by fleet (8 s left)"  # taken at 0.5 s
    every = _ask(board, inbox, RequestKind.RESUME, all_holds=True)
    board.update(time=3.0)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO") and every.pending
    board.vehicle.last.finish()
    board.update(mode="AUTO", time=3.5)
    board.tick(leaf)
    assert every.verdict is Verdict.ACCEPTED
    board.put("requests", ())
    sent = len(board.vehicle.sent)
    board.update(time=30.0)  # no hold left to lapse into a second resume
    board.tick(leaf)
    assert len(board.vehicle.sent) == sent


def test_a_failed_upload_whose_old_mission_cannot_be_put_back_sends_the_vehicle_home_and_says_so():
    board = Board()
    leaf, req = _upload_refused(board)
    board.vehicle.transfers[-1].finish("timeout")  # the restore
    assert board.tick(leaf) == Status.FAILURE
    assert board.vehicle.sent[-1] == ("set_mode", "RTL")
    assert req.verdict is Verdict.REFUSED and req.reason.startswith("the new mission did not go up") and \
        req.reason.endswith("could not be put back: upload failed: timeout; returning home (RTL)"), req.reason


def test_a_new_mission_the_vehicle_never_goes_on_to_is_given_up_and_the_old_one_put_back():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    old = board.get("mission_plan")
    req = _ask(board, inbox, RequestKind.SKIP, poi=3)
    board.tick(leaf)
    upload = board.vehicle.transfers[-1]
    upload.finish()
    board.tick(leaf)
    board.vehicle.transfers[-1].finish(items=_read_back(upload.items))
    board.tick(leaf)
    assert board.vehicle.sent[-1][0] == "set_current" and req.pending
    board.update(time=7.0)  # SET_CURRENT_TIMEOUT_S, MISSION_CURRENT still the old plan's
    board.tick(leaf)
    restore = board.vehicle.transfers[-1]
    assert list(restore.items) == list(old.items) and req.pending
    restore.finish()
    board.tick(leaf)
    board.vehicle.transfers[-1].finish(items=_read_back(old.items))
    board.tick(leaf)
    assert req.verdict is Verdict.REFUSED and req.reason.startswith("the vehicle did not go on to item") and \
        req.reason.endswith("the mission flying before was put back"), req.reason
    assert board.vehicle.sent[-1] == ("set_current", 3) and board.get("mission_plan") is old


def test_a_fleet_lease_run_out_with_no_other_hold_resumes_and_again_after_a_link_outage():
    # The fleet's hold alone: its lease run out, the mission again. Review of the pause holders: the link dropped
    # before the mission mode showed (the leaf halted); back, the vehicle still held BRAKE with nobody holding it.
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    _paused(board, inbox, leaf, 0.0, for_s=5.0, holder="fleet")
    board.put("requests", ())
    board.update(time=5.6)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "AUTO")
    leaf.stop(Status.INVALID)  # the link lost: the emergency branch took over
    sent = len(board.vehicle.sent)
    board.update(time=9.0)  # back, still in BRAKE
    board.tick(leaf)
    assert board.vehicle.sent[sent:] == [("set_mode", "AUTO")]


@pytest.mark.parametrize("fields, resumed_at", [({"for_s": 10.0, "holder": "fleet"}, 10.6), ({}, 4.0)])
def test_a_pause_cut_short_by_the_link_does_not_leave_the_vehicle_holding(fields, resumed_at):
    # Seed 7, mission 25: the fleet's pause switched PX4 to Hold, the link dropped before Hold showed and the pause
    # was refused; back, nobody held it, and it hovered until WaitLanded gave up. Its lease runs on; none: at once.
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    board.update(time=0.0)
    pause = _ask(board, inbox, RequestKind.PAUSE, **fields)
    board.tick(leaf)
    assert board.vehicle.sent[-1] == ("set_mode", "BRAKE")
    leaf.stop(Status.INVALID)  # the link lost: the emergency branch took over
    assert pause.verdict is Verdict.REFUSED and "interrupted" in pause.reason
    board.put("requests", ())
    sent = len(board.vehicle.sent)
    board.update(mode="BRAKE", time=4.0)  # back, holding in the pause's mode
    board.tick(leaf)
    if resumed_at > 4.0:
        assert board.vehicle.sent[sent:] == []  # the lease runs on
        board.update(time=resumed_at)
        board.tick(leaf)
    assert board.vehicle.sent[sent:] == [("set_mode", "AUTO")]


def test_a_pause_cut_short_before_its_mode_was_asked_for_holds_nothing():
    board, inbox = Board(), RequestInbox()
    leaf = _flying_survey(board)
    board.update(time=0.0)
    _ask(board, inbox, RequestKind.RESUME)
    board.tick(leaf)  # AUTO already: answered
    leaf.stop(Status.INVALID)
    board.put("requests", ())
    sent = len(board.vehicle.sent)
    board.update(mode="BRAKE", time=30.0)  # the pilot's brake, say: not ours to end
    board.tick(leaf)
    assert board.vehicle.sent[sent:] == []
