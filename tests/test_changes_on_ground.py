"""PoIs added and skipped through the onboard API before take-off, on the simulator: while the autopilot gets
ready (WaitStandby) they join the mission's own, checked as a change in flight is with the full pack, and they
are flown; every PoI accounted once, one MISSION_START. (Planned again and uploaded again once the mission is up:
tests/behaviours/test_change_on_ground.py.)"""

from __future__ import annotations

import pytest

from executive.mission.geodesy import distance_m
from tests.conftest import ROOT, read_trace, sim_url
from tests.flights import ApiFlight, running
from tests.test_changes_in_flight import _east
from tests.test_survey_e2e import commands, events

pytestmark = [pytest.mark.timeout(200), pytest.mark.slow]

SURVEY = ROOT / "missions" / "survey.yaml"


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_pois_added_and_skipped_while_standing_by_join_the_plan_and_are_flown(make_sim, tmp_path, autopilot):
    # It boots for 300 simulated seconds (15 s at this speed-up), its position known: the run stands by
    # (WaitStandby), and ChangeOnGround beside it takes the requests; they join the PoIs before they are planned.
    sim = make_sim(speedup=20, autopilot=autopilot, boot_s=300.0,
                   params={"SIM_BAT_MIN_PCT": 90, "SIM_BAT_DRAIN": 1800} if autopilot == "px4" else None)
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path)
    api = flight.api
    flight.wait_for("standing by", lambda s: running(s, "ChangeOnGround") and running(s, "WaitStandby")
                    and s["telemetry"]["lat_deg"] not in (None, 0.0), timeout_s=60)
    a, b = _east(-150, 120), _east(120, -60)
    added = api.add_pois([{"lat": a[0], "lon": a[1], "name": "smoke"}, {"lat": b[0], "lon": b[1], "alt": 35}])
    assert added.reason == "mission changed before take-off: PoIs 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12 to fly", \
        added
    skipped = api.skip(3)
    assert skipped.accepted, skipped
    far = api.add_poi(*_east(5000), name="too far")
    assert not far.accepted and far.reason.endswith("is 5000 m from home, beyond max_distance_m 800 m"), far
    paused = api.pause()
    assert paused.verdict == "refused" and "the mission has not started" in paused.reason, paused
    assert running(api.state(), "WaitStandby"), "it stood by no longer: the test proves less than it says"
    code, summary = flight.summary()
    sim.stop()
    assert code == 0 and summary["result"] == "completed", (summary, flight.stderr()[-3000:])
    done = [n for n in range(1, 13) if n != 3]
    assert summary["pois_done"] == done and summary["pois_reached"] == 11 and summary["pois_total"] == 12
    assert summary["changes"]["added"] == [11, 12] and summary["changes"]["skipped"] == [3]
    assert [h["why"].split(": ", 1)[1] for h in summary["changes"]["history"]] == [
        "add 2 PoIs (on the ground)", "skip PoI 3 (on the ground)"]
    trace = read_trace(sim.trace_path)
    sent = [r["fields"].get("command") for r in commands(trace)]
    assert sent.count(400) == 1 and sent.count(300) == 1, sent  # one ARM, one MISSION_START
    track = [(r["lat"], r["lon"]) for r in events(trace, "position")] or [
        (r["fields"]["lat"] / 1e7, r["fields"]["lon"] / 1e7) for r in trace
        if r.get("dir") == "out" and r.get("type") == "GLOBAL_POSITION_INT"]
    for lat, lon in (a, b):
        assert min(distance_m(lat, lon, *p) for p in track) < 12
