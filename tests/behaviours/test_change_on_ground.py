"""ChangeOnGround on the fake blackboard: PoIs added and skipped before take-off, under the checks of a change in
flight with the full pack; before the plan they join the mission's PoIs, once built they are planned and uploaded
again, an upload refused puts the old mission back. The request desk holds them for a ChangeOnGround ahead."""

from __future__ import annotations

import math

import py_trees

from behaviours import ChangeMission, ChangeOnGround, ReadPOIs
from executive.autopilots.registry import flavour_for
from executive.autopilots.storage import stored_form
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.fence import Geofence
from executive.mission.files import MissionDocument
from executive.mission.pois import PoiSource
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.types import Poi
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.requests import RequestDesk, RequestInbox, RequestKind, Verdict
from tests.fakes import HOME, Autopilot, Board, Status, flying


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north / 111_195.0, HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


POIS = tuple(Poi(*_east(100 * k, 50)) for k in range(1, 5))
FENCE = Geofence(max_distance_m=800.0, max_altitude_m=120.0)


def _waiting(board: Board, **telemetry) -> ChangeOnGround:
    """Four PoIs, nothing read or planned yet; ChangeOnGround beside the wait, on the ground at home."""
    board.put("mission", MissionContext("m", PoiSource(inline=POIS), document=MissionDocument(None, "inline", POIS),
                                        geofence=FENCE))
    if telemetry:
        board.update(**telemetry)
    leaf = ChangeOnGround(altitude_m=30.0, max_distance_m=800.0, battery_reserve_pct=30.0)
    assert board.tick(leaf) == Status.RUNNING
    return leaf


def _ask(board: Board, inbox: RequestInbox, kind: RequestKind, **fields):
    req = inbox.submit(kind, "test", **fields)
    board.put("requests", (req,))
    return req


def test_before_the_plan_added_and_skipped_pois_join_the_missions_own_and_keep_their_numbers():
    board, inbox = Board(), RequestInbox()
    leaf = _waiting(board)
    smoke, tower = Poi(*_east(250, -80), name="smoke"), Poi(*_east(-150, 120), alt=35.0)
    added = _ask(board, inbox, RequestKind.ADD_POIS, pois=(smoke, tower))
    board.tick(leaf)
    assert added.verdict is Verdict.ACCEPTED, added.reason
    assert added.reason == "mission changed before take-off: PoIs 1, 2, 3, 4, 5, 6 to fly"
    skipped = _ask(board, inbox, RequestKind.SKIP, poi=2)
    board.tick(leaf)
    assert skipped.verdict is Verdict.ACCEPTED, skipped.reason
    again = _ask(board, inbox, RequestKind.SKIP, poi=2)
    board.tick(leaf)
    assert again.verdict is Verdict.REFUSED and again.reason == "PoI 2 is skipped already"
    assert board.vehicle.sent == []  # nothing is sent before the plan: it joins it
    ground = board.get("ground_changes")
    assert ground.numbers == (1, 3, 4, 5, 6) and ground.pois == (POIS[0], POIS[2], POIS[3], smoke, tower)
    assert ground.record.added == (5, 6) and ground.record.skipped == (2,)
    # ReadPOIs reads them instead of the file's; PlanRoute and BuildMission plan and build them; ChangeMission's
    # record numbers them as the flight does, with what changed on the ground.
    assert board.tick(ReadPOIs()) == Status.SUCCESS and board.get("pois") == list(ground.pois)
    ordered, route = plan_pois(list(ground.pois), HOME, RouteParameters(altitude_m=30), home=HOME)
    board.put("route", route)
    board.put("mission_plan", build_mission(ordered, BuildParameters(altitude_m=30), Autopilot.ARDUPILOT, HOME, HOME))
    board.set(flying(mission_current_seq=1))
    board.tick(ChangeMission())
    changes = board.get("mission_changes")
    assert sorted(changes.ids) == [1, 3, 4, 5, 6] and changes.added == (5, 6) and changes.skipped == (2,)
    assert [h.why for h in changes.history] == ["request 1: add 2 PoIs (on the ground)",
                                                 "request 2: skip PoI 2 (on the ground)"]


def test_before_the_plan_a_poi_outside_the_fence_or_beyond_the_full_pack_is_refused_and_nothing_changes():
    board, inbox = Board(), RequestInbox()
    leaf = _waiting(board, battery_remaining_pct=40.0)
    far = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(-831)),))
    board.tick(leaf)
    assert far.verdict is Verdict.REFUSED
    assert far.reason == f"PoI 5 at {_east(-831)[0]:.7f}, {_east(-831)[1]:.7f} is 831 m from home, beyond " \
                         f"max_distance_m 800 m", far.reason
    # 700 m out and back on PlanRoute's 15-minute pack fits a full pack, not 40 % less the 30 % reserve.
    heavy = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(700, 300)),) * 3)
    board.tick(leaf)
    assert heavy.verdict is Verdict.REFUSED
    assert heavy.reason.startswith("not enough battery: the route needs about") and \
        "40 % left less the 30 % reserve is 10 %" in heavy.reason, heavy.reason
    ground = board.get("ground_changes")
    assert ground.pois == POIS and ground.record.added == () and len(ground.record.refused) == 4
    for kind in (RequestKind.PAUSE, RequestKind.ABORT):
        req = _ask(board, inbox, kind)
        board.tick(leaf)
        assert req.verdict is Verdict.REFUSED and "the mission has not started" in req.reason
    assert board.vehicle.sent == []


def test_without_a_home_or_position_it_refuses_for_the_moment():
    board, inbox = Board(), RequestInbox()
    leaf = _waiting(board, home_lat_deg=None, home_lon_deg=None, lat_deg=None, lon_deg=None)
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80)),))
    board.tick(leaf)
    assert req.verdict is Verdict.REFUSED and "is not being flown now" in req.reason  # the fleet asks again


def _built(board: Board) -> ChangeOnGround:
    """The four PoIs planned, built and uploaded; ChangeOnGround as the stage before the arming."""
    board.put("mission", MissionContext("m", PoiSource(inline=POIS), document=MissionDocument(None, "inline", POIS),
                                        geofence=FENCE))
    ordered, route = plan_pois(list(POIS), HOME, RouteParameters(altitude_m=30, max_distance_m=800), home=HOME)
    board.put("pois", ordered)
    board.put("route", route)
    board.put("mission_plan", build_mission(ordered, BuildParameters(altitude_m=30), Autopilot.ARDUPILOT, HOME, HOME))
    return ChangeOnGround(name="Last changes", waits=False)


def _read_back(items):
    storage = flavour_for(Autopilot.ARDUPILOT).storage
    return [stored_form(it, storage) for it in items]


def test_once_uploaded_they_are_planned_again_from_home_and_uploaded_again_before_the_start():
    board, inbox = Board(), RequestInbox()
    leaf = _built(board)
    old = board.get("mission_plan")
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80), name="smoke"),))
    assert board.tick(leaf) == Status.RUNNING and req.pending
    upload = board.vehicle.transfers[-1]
    upload.finish()
    board.tick(leaf)
    board.vehicle.transfers[-1].finish(items=_read_back(upload.items))  # read back
    board.put("requests", ())
    assert board.tick(leaf) == Status.SUCCESS  # none waits, none under way: the start flies the new mission
    assert req.verdict is Verdict.ACCEPTED and req.reason.endswith("in that order (uploaded again)"), req.reason
    new = board.get("mission_plan")
    assert new is not old and len(new.poi_seqs) == 5 and new.items[1].command == 22  # NAV_TAKEOFF first
    changes = board.get("mission_changes")
    assert sorted(changes.ids) == [1, 2, 3, 4, 5] and changes.added == (5,) and changes.done == ()
    assert not [s for s in board.vehicle.sent if s[0] in ("arm", "start_mission", "set_current")]


def test_once_uploaded_an_upload_refused_puts_the_old_mission_back_and_refuses_with_the_reason():
    board, inbox = Board(), RequestInbox()
    leaf = _built(board)
    old = board.get("mission_plan")
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80)),))
    board.tick(leaf)
    board.vehicle.transfers[-1].finish("no_space")
    board.tick(leaf)
    restore = board.vehicle.transfers[-1]
    assert restore.items == list(old.items) and req.pending
    restore.finish()
    board.tick(leaf)
    board.vehicle.transfers[-1].finish(items=_read_back(restore.items))
    board.put("requests", ())
    assert board.tick(leaf) == Status.SUCCESS
    assert req.verdict is Verdict.REFUSED and req.reason.startswith("the new mission did not go up") and \
        req.reason.endswith("the mission before was put back"), req.reason
    assert board.get("mission_plan") is old


def test_the_desk_holds_pois_added_between_the_stages_for_a_change_on_ground_ahead():
    board, inbox = Board(), RequestInbox()
    ahead, flying_leaf = ChangeOnGround(name="Last changes", waits=False), ChangeMission()
    root = py_trees.composites.Sequence("Mission", memory=True, children=[ahead, flying_leaf])
    board.setup(root)
    desk = RequestDesk(inbox, root, {}, blackboard.write, blackboard.read)
    desk.prepare()
    add = inbox.submit(RequestKind.ADD_POIS, "test", pois=(Poi(*_east(250, -80)),))
    pause = inbox.submit(RequestKind.PAUSE, "test")
    desk.before_tick()
    desk.after_tick("PlanRoute")
    assert add.pending and pause.verdict is Verdict.REFUSED  # a pause is taken once the mission flies
    ahead.initialise()  # it has run: nothing ahead takes them now
    desk.before_tick()
    desk.after_tick("Arm")
    assert add.verdict is Verdict.REFUSED and add.reason == "the mission is not being flown now (Arm)"


def test_once_uploaded_an_old_mission_that_cannot_be_put_back_fails_the_leaf_and_refuses_with_both_reasons():
    board, inbox = Board(), RequestInbox()
    leaf = _built(board)
    req = _ask(board, inbox, RequestKind.ADD_POIS, pois=(Poi(*_east(250, -80)),))
    board.tick(leaf)
    board.vehicle.transfers[-1].finish("no_space")
    board.tick(leaf)
    board.vehicle.transfers[-1].finish("timeout")  # the restore
    assert board.tick(leaf) == Status.FAILURE
    assert req.verdict is Verdict.REFUSED and req.reason.startswith("the new mission did not go up") and \
        req.reason.endswith("the mission before could not be put back: upload failed: timeout"), req.reason
    assert leaf.feedback_message == "old mission not restored (upload failed: timeout)"
