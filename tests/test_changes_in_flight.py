"""Missions changed in flight through the onboard API, on the simulator (both personalities): PoIs added and the
rest planned again, a pause and resume mid-leg, a skip, an add refused for the fence, an abort. One arm, one
MISSION_START, every PoI accounted once, landed at home."""

from __future__ import annotations

import time

import pytest

from executive.mission.geodesy import distance_m
from tests.conftest import ROOT, read_trace, sim_url
from tests.flights import ApiFlight, running
from tests.test_survey_e2e import HOME, commands, events, from_home

pytestmark = [pytest.mark.timeout(200), pytest.mark.slow]

SURVEY = ROOT / "missions" / "survey.yaml"


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    import math
    return HOME[0] + north / 111_195.0, HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


def _flying(state, reached=1):
    return running(state, "ChangeMission") and (state["progress"]["pois_reached"] or 0) >= reached


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_pois_added_pause_resume_skip_and_a_refused_add_fly_every_poi_once(make_sim, tmp_path, autopilot):
    # PX4's simulated battery falls at 100 % a minute (SIM_BAT_DRAIN 60 s) to SIM_BAT_MIN_PCT (50 %), as PX4 SITL's
    # does: on the autopilot's clock a pack of a minute or two, and every add would be refused (rightly). A floor
    # of 90 % at 30 minutes' rate is a pack the executive measures as 30 minutes long.
    sim = make_sim(speedup=20, autopilot=autopilot,
                   params={"SIM_BAT_MIN_PCT": 90, "SIM_BAT_DRAIN": 1800} if autopilot == "px4" else None)
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path)
    api = flight.api
    flight.wait_for("flying past PoI 1", _flying)
    a, b, c = _east(-150, 120), _east(120, -60), _east(60, 180)
    first = api.add_pois([{"lat": a[0], "lon": a[1], "name": "smoke"}, {"lat": b[0], "lon": b[1], "alt": 35}])
    assert first.accepted, first
    assert "mission changed: PoIs" in first.reason
    third = api.add_poi(*c, hold_s=2)
    assert third.accepted, third
    # A pause mid-leg: the vehicle holds where it is until resumed.
    paused = api.pause()
    assert paused.accepted, paused
    flight.wait_for("holding", lambda s: s["telemetry"]["mode"] in ("BRAKE", "LOITER"))
    time.sleep(0.5)  # 10 simulated seconds: BRAKE has stopped the vehicle (on a loaded machine the first state
    held = api.telemetry()  # showing BRAKE came while it was still slowing down: 8.7 m)
    time.sleep(1.5)
    still = api.telemetry()
    assert distance_m(held["lat_deg"], held["lon_deg"], still["lat_deg"], still["lon_deg"]) < 8
    assert api.resume().accepted
    # The third added PoI is skipped: the two first are flown with the survey's ten.
    progress = api.mission()
    assert progress["added"] == [11, 12, 13] and progress["pois_total"] == 13
    skipped = api.skip(13)
    assert skipped.accepted, skipped
    far = api.add_poi(*_east(5000), name="too far")
    # 5 km out: beyond the survey's max_distance_m (800 m), said as check says it, before any battery sum.
    assert not far.accepted and far.reason == (f"PoI 14 'too far' at {_east(5000)[0]:.7f}, {_east(5000)[1]:.7f} "
                                               f"is 5000 m from home, beyond max_distance_m 800 m"), far
    again = api.skip(13)
    assert again.verdict == "refused" and again.reason == "PoI 13 is skipped already"
    code, summary = flight.summary()
    sim.stop()
    assert code == 0 and summary["result"] == "completed", (summary, flight.stderr()[-3000:])
    assert summary["pois_done"] == list(range(1, 13)) and summary["pois_reached"] == 12
    assert summary["pois_total"] == 13 and summary["changes"]["skipped"] == [13]
    assert summary["changes"]["refused"] == [{"lat": _east(5000)[0], "lon": _east(5000)[1], "name": "too far"}]
    assert [h["why"].split(": ", 1)[1] for h in summary["changes"]["history"]] == [
        "add 2 PoIs", "add 1 PoI", "skip PoI 13"]
    trace = read_trace(sim.trace_path)
    sent = [r["fields"].get("command") for r in commands(trace)]
    assert sent.count(400) == 1 and sent.count(300) == 1, sent  # one ARM, one MISSION_START
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 3
    # Every added PoI was flown to (the track, sampled about every 10 m at this speed-up, passes by it).
    track = [(r["lat"], r["lon"]) for r in events(trace, "position")] or [
        (r["fields"]["lat"] / 1e7, r["fields"]["lon"] / 1e7) for r in trace
        if r.get("dir") == "out" and r.get("type") == "GLOBAL_POSITION_INT"]
    for lat, lon in (a, b):
        assert min(distance_m(lat, lon, *p) for p in track) < 12
    # The flight log has each change with its request.
    text = flight.log.read_text()
    assert "request 1 (add 2 PoIs, from 127.0.0.1) accepted" in text and '"mission_changes"' in text
    from executive.review.replay import timeline
    _, events_seen, _ = timeline(flight.log)
    changes = [e.text for e in events_seen if e.kind == "change"]
    assert any(t.startswith("request 5 (skip PoI 13, from 127.0.0.1) accepted: mission changed") for t in changes)


def test_an_abort_returns_home_and_the_run_says_who_aborted_it(make_sim, tmp_path):
    sim = make_sim(speedup=20)
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path)
    flight.wait_for("flying past PoI 2", lambda s: _flying(s, 2))
    answer = flight.api.abort("rtl")
    assert answer.accepted and answer.reason == "RTL shown", answer
    late = flight.api.add_poi(*_east(50))
    assert late.verdict == "refused", late
    code, summary = flight.summary()
    sim.stop()
    assert code == 1 and summary["result"] == "aborted", summary
    assert summary["reason"] == "aborted by request 1 (rtl) from 127.0.0.1"
    assert summary["pois_reached"] < 10 and summary["landed_at"] == "home"


def test_an_abort_after_the_last_poi_is_still_taken_on_the_way_home(make_sim, tmp_path):
    sim = make_sim(speedup=5)
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path)
    state = flight.wait_for("past the last PoI, on the way home", lambda s: (
        s["progress"]["pois_reached"] == 10 and (s["telemetry"] or {}).get("alt_rel_m", 0) > 20))
    assert running(state, "ChangeMission"), [n for n in state["tree"] if n["status"] == "RUNNING"]
    late = flight.api.add_poi(*_east(50))
    assert late.verdict == "refused" and "only a pause, a resume or an abort (rtl or land) is taken now" in \
        late.reason, late
    answer = flight.api.abort("land")
    assert answer.accepted and answer.reason == "LAND shown", answer
    code, summary = flight.summary()
    sim.stop()
    assert code == 1 and summary["result"] == "aborted", summary
    assert summary["reason"] == "aborted by request 2 (land) from 127.0.0.1"
    assert summary["pois_reached"] == 10 and summary["landed_at"] != "home", summary


def test_killed_in_the_air_after_a_change_and_started_again_it_attaches_to_the_changed_mission(make_sim, tmp_path):
    import json
    import os
    import signal
    import subprocess
    import sys
    sim = make_sim(speedup=20)
    flights = tmp_path / "flights"
    flights.mkdir()
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path, log=f"{flights}/")
    flight.wait_for("past PoI 1", _flying)
    answer = flight.api.add_poi(*_east(-150, 120), name="smoke")
    assert answer.accepted, answer
    flight.wait_for("past two PoIs of the changed mission", lambda s: (s["progress"]["pois_reached"] or 0) >= 3)
    os.kill(flight.proc.pid, signal.SIGKILL)
    flight.proc.wait(10)
    killed = time.monotonic()
    again = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(SURVEY), "--connect", sim_url(sim),
                            "--json", "--log", f"{flights}/"], cwd=ROOT, capture_output=True, text=True, timeout=150)
    sim.stop()
    summary = json.loads(again.stdout.strip().splitlines()[-1])
    assert again.returncode == 0 and summary["result"] == "completed", (summary, again.stderr[-3000:])
    assert "ended in the air after its mission changed" in again.stderr and "attached in flight" in again.stderr
    assert summary["pois_done"] == list(range(1, 12)) and summary["changes"]["added"] == [11]
    trace = read_trace(sim.trace_path)
    after = commands(trace, after=killed)
    assert not [r for r in after if r["fields"].get("command") in (400, 300)], after  # no arm, no start
    uploads = [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_COUNT" and r["wall"] > killed
               and r["fields"].get("mission_type", 0) == 0]
    assert uploads == []
    assert from_home(events(trace, "landed")[-1]) < 3


def test_an_added_poi_outside_the_fence_is_refused_409_with_checks_reason_and_the_flight_completes(make_sim,
                                                                                                   tmp_path):
    # The survey (max_distance_m 800, max_altitude_m 120) with an exclusion circle 300 m north of home, clear of
    # its route: an add 831 m away, one at 150 m and one inside the circle are each refused with check's reason.
    zone = _east(0, 300)
    mission = tmp_path / "fenced.yaml"
    text = (SURVEY.read_text().replace("tree: ../trees/survey.yaml", f"tree: {ROOT / 'trees/survey.yaml'}")
            .replace("file: path.poi", f"file: {ROOT / 'missions/path.poi'}"))
    zone_line = len(text.splitlines()) + 3
    mission.write_text(text + f"fence:\n  zones:\n    - exclusion: {{center: [{zone[0]:.7f}, {zone[1]:.7f}], "
                              f"radius_m: 50}}\n")
    sim = make_sim(speedup=20)
    flight = ApiFlight(mission, sim_url(sim), tmp_path)
    flight.wait_for("flying past PoI 1", _flying)
    far, high = _east(-831), _east(100, -60)
    said = {
        "far": f"PoI 11 at {far[0]:.7f}, {far[1]:.7f} is 831 m from home, beyond max_distance_m 800 m",
        "high": "PoI 11 'high': altitude 150 m is above the geofence ceiling max_altitude_m 120 m",
        "zone": f"PoI 11 at {zone[0]:.7f}, {zone[1]:.7f} is inside the exclusion circle of 50 m at "
                f"{mission}:{zone_line}:18",
    }
    for answer, key in ((flight.api.add_poi(*far), "far"), (flight.api.add_poi(*high, alt=150, name="high"), "high"),
                        (flight.api.add_poi(*zone), "zone")):
        assert answer.status == 409 and answer.verdict == "refused", answer
        assert answer.reason == said[key], answer
    code, summary = flight.summary()
    sim.stop()
    assert code == 0 and summary["result"] == "completed", (summary, flight.stderr()[-3000:])
    assert summary["pois_reached"] == 10 and summary["changes"]["added"] == [] and not summary["emergencies"]
    assert len(summary["changes"]["refused"]) == 3
    trace = read_trace(sim.trace_path)
    uploads = [r for r in trace if r.get("dir") == "in" and r.get("type") == "MISSION_COUNT"
               and r["fields"].get("mission_type", 0) == 0]
    assert len(uploads) == 1, uploads  # the mission's own, before take-off: nothing after a refusal


def test_over_tls_a_poi_added_by_bt_exec_poi_add_over_https_is_flown(make_sim, tmp_path):
    # `run --api ... --api-cert --api-key` serves HTTPS; `bt-exec poi add --api https://... --api-ca` is accepted,
    # and the same command with a pinned fingerprint that is not the certificate's sends nothing.
    import os
    import subprocess
    import sys

    trustme = pytest.importorskip("trustme")
    from executive.api.client import ApiClient
    from tests.flights import TOKEN
    ca = trustme.CA()
    leaf = ca.issue_cert("127.0.0.1")
    cert, key, ca_file = tmp_path / "api.pem", tmp_path / "api.key", tmp_path / "ca.pem"
    leaf.cert_chain_pems[0].write_to_path(str(cert))
    leaf.private_key_pem.write_to_path(str(key))
    os.chmod(key, 0o600)
    ca.cert_pem.write_to_path(str(ca_file))
    sim = make_sim(speedup=20)
    flight = ApiFlight(SURVEY, sim_url(sim), tmp_path, "--api-cert", str(cert), "--api-key", str(key))
    assert flight.url.startswith("https://127.0.0.1:"), flight.url
    flight.api = ApiClient(flight.url, token=TOKEN, ca_file=ca_file)
    flight.wait_for("flying past PoI 1", _flying)
    a = _east(-150, 120)
    poi = [sys.executable, "-m", "executive.cli", "poi", "add", "--lat", str(a[0]), "--lon", str(a[1]),
           "--name", "smoke", "--api", flight.url, "--api-token", str(tmp_path / "api.token")]
    wrong = subprocess.run([*poi, "--api-fingerprint", "sha256:" + ":".join(["AB"] * 32)], cwd=ROOT,
                           capture_output=True, text=True, timeout=60)
    assert wrong.returncode == 3 and "is not who it should be" in wrong.stderr, wrong.stderr
    added = subprocess.run([*poi, "--api-ca", str(ca_file)], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert added.returncode == 0 and "request 1 accepted: mission changed" in added.stdout, (added.stdout,
                                                                                              added.stderr)
    code, summary = flight.summary()
    sim.stop()
    assert code == 0 and summary["result"] == "completed", (summary, flight.stderr()[-3000:])
    assert summary["pois_done"] == list(range(1, 12)) and summary["changes"]["added"] == [11]
    assert "onboard API on https://127.0.0.1:" in flight.stderr()
