"""The emergency subtree of trees/emergency.yaml ticked against the fake blackboard."""

import time

import pytest

from behaviours import leaf_registry
from executive.autopilots.ardupilot import STORAGE as ARDUPILOT
from executive.autopilots.storage import stored_form
from executive.tree.loader.build import build_tree
from executive.tree.loader.parse import load_tree
from tests.conftest import ROOT
from tests.fakes import ACCEPTED, Status, flying, snapshot


@pytest.fixture
def survey(board):
    tree = load_tree(ROOT / "trees" / "survey.yaml", leaf_registry())
    params = {n: d.default for n, d in tree.parameters.items() if not d.required}
    params.update(altitude_m=40.0)
    root = build_tree(tree, params, leaf_registry())
    board.setup(root)
    return root


def _tick(root):
    root.tick_once()
    return root.status


def _running_leaves(root):
    return [n.name for n in root.iterate() if not n.children and n.status == Status.RUNNING]


def test_critical_outranks_low_and_switches_rtl_to_land(board, survey):
    board.set(flying(battery_remaining_pct=20, mode="AUTO"))
    assert _tick(survey) == Status.RUNNING
    assert _running_leaves(survey) == ["ReturnToLaunch"]
    assert board.vehicle.sent[-1] == ("set_mode", "RTL")
    board.vehicle.last.finish(ACCEPTED)
    board.set(flying(battery_remaining_pct=9, mode="RTL", time=5))
    _tick(survey)
    assert _running_leaves(survey) == ["LandNow"]
    assert board.vehicle.sent[-1] == ("set_mode", "LAND")
    assert board.get("emergency") == ("battery_low", "battery_critical")


def test_latched_mission_never_resumes(board, survey):
    board.set(flying(battery_remaining_pct=20))
    _tick(survey)
    board.set(flying(battery_remaining_pct=90, mode="RTL", time=2))
    _tick(survey)
    assert _running_leaves(survey) == ["ReturnToLaunch"]
    names = {n.name: n.status for n in survey.iterate()}
    assert names["Mission"] == Status.INVALID


def test_before_take_off_an_emergency_means_no_arm(board, survey):
    board.set(snapshot(battery_remaining_pct=20))
    assert _tick(survey) == Status.SUCCESS  # the emergency branch ended the run
    assert board.get("emergency") == ("battery_low",)
    assert board.vehicle.sent == []


def test_pilot_override_outranks_battery(board, survey):
    board.vehicle.set_mode("AUTO").finish(ACCEPTED)
    board.vehicle.mode_state()
    board.set(flying(battery_remaining_pct=20, mode="AUTO"))
    _tick(survey)
    assert _running_leaves(survey) == ["ReturnToLaunch"]
    board.vehicle.last.finish(ACCEPTED)
    board.vehicle.mode_state()
    board.set(flying(battery_remaining_pct=20, mode="RTL", time=1))
    _tick(survey)
    board.set(flying(battery_remaining_pct=20, mode="LOITER", time=2))
    _tick(survey)
    assert _running_leaves(survey) == ["Watch until landed"]
    sent = list(board.vehicle.sent)
    board.set(flying(battery_remaining_pct=5, mode="LOITER", time=3))
    _tick(survey)
    assert board.vehicle.sent == sent  # never fights the pilot, even at critical
    board.set(snapshot(mode="LAND", time=100))
    assert _tick(survey) == Status.SUCCESS


def _answer_everything(board):
    for req in board.vehicle.requests:
        if not req.finished:
            req.finish(ACCEPTED)
    for t in board.vehicle.transfers:
        if not t.finished:
            # What ArduPilot hands back of what it was sent.
            items = ([stored_form(i, ARDUPILOT) for i in board.get("mission_plan").items] if t.mission_type == 0
                     else []) if t.kind == "download" else None
            t.finish("accepted", items=items)
    board.vehicle.mode_state()


def _through_preflight(board, survey):
    """The survey ticked until MonitorMission runs, every request answered at once; the time then."""
    from executive.mission.pois import PoiSource
    from executive.mission.types import Poi
    from executive.tree.blackboard import MissionContext
    board.put("mission", MissionContext("m", PoiSource(inline=(Poi(-30.0724, -51.1194),))))
    t = 0.0
    for _ in range(2000):
        t += 0.1
        board.update(time=t)
        _tick(survey)
        _answer_everything(board)
        if "MonitorMission" in _running_leaves(survey):
            break
        if "PlanRoute" in _running_leaves(survey):
            time.sleep(0.01)  # its worker process plans in wall time
    return t


def test_back_from_an_outage_below_critical_lands_at_once_before_any_resync(board, survey):
    # Campaign seed 12, flight 193: the charge fell below critical during a 7 s outage; LinkLost's resync used to
    # hold every emergency 1.25 s more, waiting for a second heartbeat and MISSION_CURRENT.
    t = _through_preflight(board, survey)
    board.set(flying(mode="AUTO", mission_current_seq=2, mission_current_time=t, time=t))
    _tick(survey)
    board.set(flying(mode="AUTO", link_ok=False, time=t + 1))
    _tick(survey)
    sent = len(board.vehicle.sent)
    board.set(flying(mode="AUTO", heartbeats=50, battery_remaining_pct=4.0, time=t + 8, link_outages=1))
    _tick(survey)  # the first tick back
    assert "LandNow" in _running_leaves(survey)
    assert board.vehicle.sent[sent:] == [("set_mode", "LAND")], board.vehicle.sent[sent:]


def test_link_loss_holds_the_mission_and_never_repeats_preflight(board, survey, tmp_path):
    t = _through_preflight(board, survey)
    # The mission up and read back, the (empty) fence and rally points read and found right, then flying.
    assert [s[0] for s in board.vehicle.sent] == ["upload", "download", "download", "download", "set_mode", "arm",
                                                  "set_mode", "start_mission"]
    board.set(flying(mode="AUTO", mission_current_seq=2, mission_current_time=t, time=t))
    _tick(survey)
    assert _running_leaves(survey) == ["MonitorMission", "ChangeMission"]
    sent = list(board.vehicle.sent)
    board.set(flying(mode="AUTO", link_ok=False, time=t + 1))
    _tick(survey)
    assert _running_leaves(survey) == ["LinkLost"]
    board.set(flying(mode="AUTO", heartbeats=50, mission_current_seq=2, mission_current_time=t + 8,
                     time=t + 8, link_outages=1))
    _tick(survey)  # back: the emergencies find nothing; LinkResync asks for MISSION_CURRENT and holds the mission
    assert _running_leaves(survey) == ["LinkResync"]
    board.set(flying(mode="AUTO", heartbeats=51, mission_current_seq=2, mission_current_time=t + 8.2,
                     time=t + 8.3, link_outages=1))
    _tick(survey)
    assert _running_leaves(survey) == ["MonitorMission", "ChangeMission"]
    new = board.vehicle.sent[len(sent):]
    assert new == [("request_message", 42)]  # MISSION_CURRENT; no upload, no arm
