"""Missions changed in flight through the onboard API, on the real autopilots: the survey with default settings,
three PoIs added mid-flight, a pause and resume mid-leg, one added PoI skipped, an add refused for the fence;
all twelve flown in the re-planned order, one ARM and one MISSION_START, landed at home.

This flight is also the survey's with default settings (tests/sitl/test_flights.py flew it alone before): the
fence parameters it writes and the lists it finds on board are held here."""

from __future__ import annotations

import math
import time
from pathlib import Path

import pytest

from executive.mission.geodesy import distance_m
from tests.conftest import ROOT
from tests.flights import TOKEN, ApiFlight, running
from tests.sitl.conftest import HOME, Px4, Sitl, _running, short_survey

pytestmark = [pytest.mark.sitl, pytest.mark.slow, pytest.mark.timeout(420)]

ARM, START = 400, 300


@pytest.fixture(params=["arducopter", "px4"])
def autopilot(request, tmp_path):
    # PX4 SITL's battery (SIH) falls at 100 % a minute (SIM_BAT_DRAIN 60 s) to SIM_BAT_MIN_PCT (50 %) and stays:
    # measured on the autopilot's clock, that is a pack of a minute or two, and every add is refused (rightly).
    # A floor of 90 % reached over 30 minutes' rate is a pack the executive measures as 30 minutes long.
    # ArduCopter SITL's pack lasts about 10 simulated minutes: the survey leaves it near BatteryLow's 25 %, and
    # the executive rightly refuses what would not fit. A pack three times as large, as BATT_CAPACITY tells its
    # monitor, leaves room for the PoIs this test adds.
    yield from _running(Sitl(tmp_path, params={"BATT_CAPACITY": 10000}) if request.param == "arducopter"
                        else Px4(tmp_path, params={"SIM_BAT_MIN_PCT": 90, "SIM_BAT_DRAIN": 1800}))


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north / 111_195.0, HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


def test_pois_added_in_flight_are_flown_with_the_survey_once_each(autopilot, tmp_path):
    relay = autopilot.relay()
    try:
        flight = ApiFlight(ROOT / "missions" / "survey.yaml", relay.url, tmp_path)
        api = flight.api
        flight.wait_for("past PoI 1", lambda s: running(s, "ChangeMission") and s["progress"]["pois_reached"] >= 1,
                        timeout_s=240)
        a, b, c = _east(-150, 120), _east(120, -60), _east(60, 180)
        added = api.add_pois([{"lat": a[0], "lon": a[1], "name": "smoke"}, {"lat": b[0], "lon": b[1], "alt": 35}],
                             wait_s=20)
        assert added.accepted, (added, flight.stderr()[-3000:])
        third = api.add_poi(*c, wait_s=20)
        assert third.accepted, third
        paused = api.pause(wait_s=20)
        assert paused.accepted, paused
        held = api.telemetry()
        time.sleep(2.0)
        still = api.telemetry()
        moved = distance_m(held["lat_deg"], held["lon_deg"], still["lat_deg"], still["lon_deg"])
        assert moved < 10, f"moved {moved:.1f} m while paused ({still['mode']})"
        resumed = api.resume(wait_s=20)
        assert resumed.accepted, resumed
        skipped = api.skip(13, wait_s=20)
        assert skipped.accepted, skipped
        far = api.add_poi(*_east(5000), wait_s=20)
        assert far.verdict == "refused" and far.reason.endswith("is 5000 m from home, beyond max_distance_m 800 m"), far
        if autopilot.kind == "arducopter":
            _the_live_view_follows(flight)
        code, summary = flight.summary(timeout_s=360)
    finally:
        relay.close()
    assert code == 0 and summary["result"] == "completed", (summary, flight.stderr()[-4000:])
    assert summary["pois_done"] == list(range(1, 13)) and summary["pois_total"] == 13
    assert summary["changes"]["added"] == [11, 12, 13] and summary["changes"]["skipped"] == [13]
    assert summary["landed_at"] == "home", summary
    # PX4 sends each reached seq about ten times: one the new mission reaches with the seq the old one's last
    # reached had, within those seconds, counts when MISSION_CURRENT goes past it (unconfirmed, never lost).
    assert set(summary["pois_unconfirmed"]) <= (set(summary["pois_done"]) if autopilot.kind == "px4" else set())
    assert "read-back" not in flight.stderr() and "EMERGENCY" not in flight.stderr()
    # The autopilot enforces the mission's fence itself: its parameters written (only those not right already,
    # each confirmed by its PARAM_VALUE), the empty fence and rally lists found on board.
    fence = summary["fence"]
    assert fence["parameters_written"] == (
        {"FENCE_TYPE": 3, "FENCE_ALT_MAX": 120, "FENCE_RADIUS": 800, "FENCE_ENABLE": 1}
        if autopilot.kind == "arducopter" else {"GF_MAX_HOR_DIST": 800, "GF_MAX_VER_DIST": 120, "GF_ACTION": 3})
    assert fence["uploaded"] == {"fence": "0 on board already", "rally points": "0 on board already"}
    sent = [m.command for m in relay.messages(kinds=("COMMAND_LONG", "COMMAND_INT"), delivered_only=True)]
    assert sent.count(ARM) == 1 and sent.count(START) == 1, sent
    uploads = relay.messages(kinds=("MISSION_COUNT",), delivered_only=True)
    assert len([m for m in uploads if m.mission_type == 0]) >= 4  # the survey, three changes (resends aside)


def _the_live_view_follows(flight: ApiFlight) -> None:
    """The live view in headless chromium during ArduCopter's flight: the tree coloured by its ticks, the real
    vehicle's mode, the added PoIs numbered on the map, the track growing (tests/test_live_view.py has the rest)."""
    from tests.browser import browser, missing, node_status, shot, until
    if missing() is not None:
        print(f"the live view not looked at: {missing()}")
        return
    with browser() as driver:
        driver.get(flight.url + "/#token=" + TOKEN)
        until("flying in the page", lambda: node_status(driver, "MonitorMission") == "RUNNING", 30)
        assert node_status(driver, "UploadMission") == "SUCCESS" and node_status(driver, "BatteryLow") == "FAILURE"
        until("AUTO shown", lambda: driver.execute_script("return document.getElementById('v-mode').textContent")
              == "AUTO", 20)
        added = driver.execute_script("return [...document.querySelectorAll('#map .poi.added')].map("
                                      "g => +g.dataset.poi).sort()")
        assert added == [11, 12], added  # 13 was skipped
        points = driver.execute_script("return +document.getElementById('track').dataset.points")
        until("the track grown", lambda: driver.execute_script(
            "return +document.getElementById('track').dataset.points") > points, 30)
        shot(driver, "sitl-arducopter-live-view.png")


@pytest.fixture(params=["arducopter", "px4"])
def default_autopilot(request, tmp_path):
    yield from _running(Sitl(tmp_path) if request.param == "arducopter" else Px4(tmp_path))


def test_an_added_poi_outside_the_fence_is_refused_409_and_nothing_goes_up(default_autopilot, tmp_path):
    """The survey's first three PoIs (max_distance_m 800, max_altitude_m 120) with an exclusion circle 300 m north
    of home, clear of its route, with default settings: an add 831 m away, one at 150 m and one inside the circle
    are each refused 409 with check's reason; no mission goes up after the survey's, and the survey completes."""
    zone = _east(0, 300)
    text = short_survey(tmp_path, 3).read_text()
    zone_at = f"{tmp_path / 'fenced.yaml'}:{len(text.splitlines()) + 3}:18"
    mission = tmp_path / "fenced.yaml"
    mission.write_text(text + f"fence:\n  zones:\n    - exclusion: {{center: [{zone[0]:.7f}, {zone[1]:.7f}], "
                              f"radius_m: 50}}\n")
    far, high = _east(-831), _east(100, -60)
    relay = default_autopilot.relay()
    try:
        flight = ApiFlight(mission, relay.url, tmp_path)
        flight.wait_for("past PoI 1", lambda s: running(s, "ChangeMission") and s["progress"]["pois_reached"] >= 1,
                        timeout_s=240)
        answers = [flight.api.add_poi(*far, wait_s=20), flight.api.add_poi(*high, alt=150, wait_s=20),
                   flight.api.add_poi(*zone, wait_s=20)]
        code, summary = flight.summary(timeout_s=360)
    finally:
        relay.close()
    assert [(a.status, a.reason) for a in answers] == [
        (409, f"PoI 4 at {far[0]:.7f}, {far[1]:.7f} is 831 m from home, beyond max_distance_m 800 m"),
        (409, "PoI 4: altitude 150 m is above the geofence ceiling max_altitude_m 120 m"),
        (409, f"PoI 4 at {zone[0]:.7f}, {zone[1]:.7f} is inside the exclusion circle of 50 m at {zone_at}"),
    ], answers
    assert code == 0 and summary["result"] == "completed", (summary, flight.stderr()[-4000:])
    assert summary["pois_reached"] == 3 and len(summary["changes"]["refused"]) == 3
    assert "EMERGENCY" not in flight.stderr()
    uploads = relay.messages(kinds=("MISSION_COUNT",), delivered_only=True)
    counts = {m.count for m in uploads if m.mission_type == 0}
    assert len(counts) == 1, counts  # the survey's (resends aside): nothing after a refusal


def _gated(mission: Path, folder: Path) -> Path:
    """``mission`` held on the ground until its ``fleet_start`` input is set, as a fleet's coordinator holds each
    vehicle (executive.fleet.executives.gated_tree: WaitForStart, ChangeOnGround beside it)."""
    import yaml

    from executive.fleet.executives import gated_tree
    doc = yaml.safe_load(mission.read_text())
    doc["tree"] = str(gated_tree(ROOT / "trees" / "survey.yaml", folder / "gated.tree.yaml"))
    mission.write_text(yaml.safe_dump(doc))
    return mission


def test_a_poi_added_on_the_ground_is_flown_and_an_abort_after_the_last_is_taken_on_the_way_home(
        default_autopilot, tmp_path):
    """The survey's first three PoIs, held on the ground as a fleet holds it: a PoI added through the API while it
    waits joins the mission before its route is planned (ChangeOnGround, with the full pack); released, it flies
    the four; an abort to LAND after the last is taken on the way home. Default settings."""
    relay = default_autopilot.relay()
    added_at = _east(100, -60)
    try:
        flight = ApiFlight(_gated(short_survey(tmp_path, 3), tmp_path), relay.url, tmp_path)
        flight.wait_for("waiting for the release, with a position", lambda s: running(s, "ChangeOnGround") and (
            s["telemetry"] or {}).get("lat_deg") not in (None, 0.0), timeout_s=120)
        added = flight.api.add_poi(*added_at, name="found", wait_s=20)
        assert added.accepted and added.reason == "mission changed before take-off: PoIs 1, 2, 3, 4 to fly", (
            added, flight.stderr()[-3000:])
        assert flight.api.set_input("fleet_start", True, wait_s=20).accepted
        state = flight.wait_for("past the last PoI, on the way home", lambda s: (
            s["progress"]["pois_reached"] == 4 and (s["telemetry"] or {}).get("alt_rel_m", 0) > 20), timeout_s=300)
        assert running(state, "ChangeMission"), [n["name"] for n in state["tree"] if n["status"] == "RUNNING"]
        answer = flight.api.abort("land", wait_s=20)
        assert answer.accepted and answer.reason == "LAND shown", (answer, flight.stderr()[-3000:])
        code, summary = flight.summary(timeout_s=300)
    finally:
        relay.close()
    assert code == 1 and summary["result"] == "aborted", (summary, flight.stderr()[-4000:])
    assert summary["reason"] == "aborted by request 3 (land) from 127.0.0.1" and summary["pois_reached"] == 4
    assert summary["pois_done"] == [1, 2, 3, 4] and summary["changes"]["added"] == [4]
    assert [h["why"] for h in summary["changes"]["history"]] == ["request 1: add 1 PoI (on the ground)"]
    sent = [m.command for m in relay.messages(kinds=("COMMAND_LONG", "COMMAND_INT"), delivered_only=True)]
    assert sent.count(ARM) == 1 and sent.count(START) == 1, sent
    uploads = relay.messages(kinds=("MISSION_COUNT",), delivered_only=True)
    assert len({m.count for m in uploads if m.mission_type == 0}) == 1  # one mission, with the PoI, uploaded once
