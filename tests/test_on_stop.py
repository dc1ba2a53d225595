"""What SIGTERM does to a flying vehicle is the mission's on_stop (issue 13): continue, rtl or land."""

import json
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import ROOT, read_trace, sim_url
from tests.test_survey_e2e import commands, events, survey_with

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]
RTL, LAND = 6, 9  # ArduCopter custom modes


def _stopped_mid_survey(make_sim, tmp_path, on_stop):
    mission = survey_with(tmp_path)
    if on_stop is not None:
        mission.write_text(mission.read_text() + f"on_stop: {on_stop}\n")
    sim = make_sim(speedup=10, gps_delay_s=2, prearm_s=1)
    log = tmp_path / "run.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(mission), "--connect", sim_url(sim),
                             "--json", "--log", str(log)], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    end = time.monotonic() + 90
    while time.monotonic() < end and not (log.exists() and "1/10 PoIs reached" in log.read_text()):
        time.sleep(0.1)
    signalled = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=30)
    time.sleep(1.0)  # what the vehicle does next
    sim.stop()
    summary = json.loads(out.strip().splitlines()[-1])
    after = list(commands(read_trace(sim.trace_path), after=signalled))
    return proc.returncode, summary, err, after, read_trace(sim.trace_path), signalled


def _modes(after):
    return [int(r["fields"]["param2"]) for r in after if r["fields"].get("command") == 176]


def test_continue_is_the_default_and_commands_nothing(make_sim, tmp_path):
    code, summary, err, after, trace, signalled = _stopped_mid_survey(make_sim, tmp_path, None)
    assert code == 1 and "stopped by SIGTERM; on_stop continue: left flying in AUTO" in summary["reason"], summary
    assert after == [], after
    assert "on_stop continue: the autopilot flies on as it is (AUTO, armed)" in err
    reached = [e for e in events(trace, "item_reached") if e["wall"] > signalled]
    assert reached  # still flying its mission


@pytest.mark.parametrize("on_stop, mode, name", [("rtl", RTL, "RTL"), ("land", LAND, "LAND")])
def test_rtl_and_land_switch_the_mode_and_see_it_shown(make_sim, tmp_path, on_stop, mode, name):
    code, summary, err, after, trace, signalled = _stopped_mid_survey(make_sim, tmp_path, on_stop)
    assert code == 1 and f"on_stop {on_stop}: {name} shown" in summary["reason"], (summary, err[-1500:])
    assert _modes(after) == [mode], after
    assert f"on_stop {on_stop}: switching to {name}" in err
    changed = [e for e in events(trace, "mode") if e["wall"] > signalled]
    assert changed and changed[0]["mode"] == name, changed


def test_an_unknown_on_stop_is_a_file_line_error(tmp_path):
    mission = survey_with(tmp_path)
    mission.write_text(mission.read_text() + "on_stop: hover\n")
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "check", str(mission)], capture_output=True,
                          text=True, cwd=ROOT, timeout=30)
    assert proc.returncode == 2 and f"{mission}:" in proc.stderr and "on_stop" in proc.stderr, proc.stderr
