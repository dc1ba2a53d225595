"""A restart in the air (issue 13): bt-exec killed with -9 mid-survey and started again never uploads or arms.
The same mission: it reads it back, attaches and monitors to the end. Another: it only watches and says why."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT, read_trace, sim_url
from tests.test_survey_e2e import commands, events, from_home, survey_with

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]


def _kill_mid_survey(url, mission, log, reached="3/10 PoIs reached"):
    first = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(mission), "--connect", url,
                              "--log", str(log)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    end = time.monotonic() + 120
    while time.monotonic() < end and not (log.exists() and reached in log.read_text()):
        time.sleep(0.05)
    assert log.exists() and reached in log.read_text(), "the first run never got that far"
    os.kill(first.pid, signal.SIGKILL)
    first.wait(10)
    return time.monotonic()


def _killed_then_again(make_sim, tmp_path, first, second):
    """Fly ``first`` against a simulator, kill -9 it mid-survey, start ``second``; (code, summary, stderr,
    the simulator's trace, when the kill was)."""
    sim = make_sim(speedup=20, gps_delay_s=2, prearm_s=1)
    url = sim_url(sim)
    killed = _kill_mid_survey(url, first, tmp_path / "first.jsonl")
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(second), "--connect", url, "--json",
                           "--log", str(tmp_path / "second.jsonl")], cwd=ROOT, capture_output=True, text=True,
                          timeout=150)
    sim.stop()
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    return proc.returncode, summary, proc.stderr, read_trace(sim.trace_path), killed


def test_restarted_in_the_air_it_attaches_to_its_own_mission_and_flies_it_to_the_end(make_sim, tmp_path):
    mission = survey_with(tmp_path)
    code, summary, err, trace, killed = _killed_then_again(make_sim, tmp_path, mission, mission)
    assert code == 0 and summary["result"] == "completed", (summary, err[-2500:])
    assert summary["pois_reached"] == 10 and summary["emergencies"] == []
    assert "already armed (AUTO): attaching" in err and "attached in flight" in err
    after = commands(trace, after=killed)
    assert not [r for r in after if r["fields"].get("command") in (400, 300)], after  # no arm, no start
    uploads = [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_COUNT" and not r.get("dropped")]
    assert len(uploads) == 1 and uploads[0]["wall"] < killed  # the first run's, never again
    assert [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_REQUEST_LIST" and r["wall"] > killed]
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2


def test_restarted_in_the_air_with_another_mission_it_only_watches_and_says_why(make_sim, tmp_path):
    flown, other = survey_with(tmp_path), tmp_path / "other.yaml"
    import yaml
    doc = yaml.safe_load(flown.read_text())
    doc["parameters"]["altitude_m"] = 55.0
    other.write_text(yaml.safe_dump(doc))
    code, summary, err, trace, killed = _killed_then_again(make_sim, tmp_path, flown, other)
    assert code == 1 and "watched to the ground, commanding nothing" in summary["reason"], (summary, err[-2500:])
    assert "the mission on board is not this one" in summary["reason"]
    # Not one command that flies (stream requests, SET_MESSAGE_INTERVAL, only ask for telemetry), no upload.
    sent = [r for r in commands(trace, after=killed) if r["fields"].get("command") not in (511, 512)]
    sent += [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_COUNT" and r["wall"] > killed]
    assert sent == [], [(r["type"], r["fields"].get("command"), r["fields"].get("param1")) for r in sent]
    assert len(events(trace, "landed")) == 1 and events(trace, "disarmed")
