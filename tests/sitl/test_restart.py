"""A restart in the air on real autopilots (issue 13): bt-exec killed with -9 mid-survey on ArduCopter and PX4
SITL and started again uploads nothing and arms nothing; it attaches to its own mission and flies it home."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.mission.geodesy import distance_m
from tests.conftest import ROOT
from tests.sitl.conftest import HOME, bt_exec

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(400)]
FLYING = {400, 300, 176, 20, 21, 22, 192}  # ARM_DISARM, MISSION_START, DO_SET_MODE, RTL, LAND, TAKEOFF, REPOSITION


def why_it_stopped(proc, log, autopilot) -> str:
    """What ended a run early: its exit code, the log's events and autopilot texts, the autopilot's console."""
    lines = [f"the first run never got that far (exit code {proc.poll()})"]
    for line in log.read_text().splitlines() if log.exists() else ():
        try:
            record = json.loads(line)
        except ValueError:
            continue
        if record.get("nodes"):
            lines.append(f"{record['t']:8.3f} nodes {record['nodes']} {record.get('feedback', {})}")
        for event in record.get("events", []):
            lines.append(f"{record['t']:8.3f} {event.get('logger')}: {event.get('message')}")
        for text in record.get("telemetry", {}).get("statustext", []):
            lines.append(f"{record['t']:8.3f} STATUSTEXT {text}")
        if "summary" in record:
            lines.append(f"summary: {record['summary']}")
    lines += ["autopilot console:", *autopilot.log_path.read_text().splitlines()[-40:]]
    return "\n".join(lines)


def test_killed_mid_survey_and_started_again_it_attaches_and_flies_it_home(autopilot, tmp_path):
    """Five of the survey's PoIs (not ten: the same claim in less of CI's half hour), killed at the second."""
    from tests.sitl.conftest import short_survey
    mission = short_survey(tmp_path, 5)
    first_log = tmp_path / "first.jsonl"
    first = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(mission),
                              "--connect", autopilot.url, "--log", str(first_log)], cwd=ROOT,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    end = time.monotonic() + 240
    while time.monotonic() < end and not (first_log.exists() and "2/5 PoIs reached" in first_log.read_text()):
        time.sleep(0.1)
    assert "2/5 PoIs reached" in first_log.read_text(), why_it_stopped(first, first_log, autopilot)
    os.kill(first.pid, signal.SIGKILL)
    first.wait(10)

    tlog, log = tmp_path / "second.tlog", tmp_path / "second.jsonl"
    code, summary, err = bt_exec("run", str(mission), "--connect", autopilot.url,
                                 "--json", "--tlog", str(tlog), "--log", str(log))
    assert code == 0 and summary["result"] == "completed", f"{summary}\n{err[-3000:]}"
    assert summary["pois_reached"] == summary["pois_total"] == 5
    assert "attached in flight" in err and summary["emergencies"] == []
    ours = []
    reader = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    while (m := reader.recv_msg()) is not None:
        if m.get_srcComponent() == mavutil.mavlink.MAV_COMP_ID_ONBOARD_COMPUTER:
            ours.append(m)
    kinds = {m.get_type() for m in ours}
    assert "MISSION_REQUEST_LIST" in kinds and "MISSION_COUNT" not in kinds and "SET_MODE" not in kinds
    flying = [m.command for m in ours if m.get_type() in ("COMMAND_LONG", "COMMAND_INT") and m.command in FLYING]
    assert flying == [], flying
    from tests.sitl.test_flights import flight_log
    telemetry, _ = flight_log(log)
    assert telemetry["armed"] is False
    assert distance_m(HOME[0], HOME[1], telemetry["lat_deg"], telemetry["lon_deg"]) < 5
