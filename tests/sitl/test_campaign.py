"""A small campaign against the real ArduCopter (issue 23): one SITL per flight, two workers, the faults SITL can
take caused from outside it (its link through a relay, a ground station on SERIAL1), every flight checked by the
same rules as on the simulator; and one flight flown again by its replay command, with the same faults at the
same points of the autopilot's time and the same verdict."""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys

import pytest

from executive.campaign.sitl_target import FAULTS_LOG
from executive.sim.faults import parse_fault
from tests.conftest import ROOT
from tests.sitl.conftest import ARDUCOPTER, NO_ARDUCOPTER, SITL_DIR

pytestmark = [pytest.mark.timeout(600),
              pytest.mark.skipif(not os.access(ARDUCOPTER, os.X_OK), reason=NO_ARDUCOPTER)]

# Seed 30's first four flights at these rates hold every class SITL takes: battery (low, critical, low then
# critical), GPS loss, outages, loss, garbage, the pilot's LOITER then LAND, ArduPilot's own battery failsafe, and
# a wind of 13.4 m/s (SITL's SIM_WIND_SPD, from the flight's parameter file).
FAULTS = "battery=0.5,gps=0.25,outage=0.4,loss=0.3,garbage=0.3,pilot=0.3,failsafe=0.3,wind=0.4"


def _campaign(out, *more):
    return subprocess.run([sys.executable, "-m", "executive.cli", "campaign", str(ROOT / "missions" / "survey.yaml"),
                           "--autopilot", "ardupilot-sitl", "--sitl", str(SITL_DIR), "--seed", "30", "--faults",
                           FAULTS, "--workers", "2", "-o", str(out), *more],
                          capture_output=True, text=True, cwd=ROOT, timeout=540)


def _caused(folder):
    """(kind, value, autopilot seconds) of each timed fault the relay and the ground station caused."""
    events = [json.loads(line) for line in (folder / FAULTS_LOG).read_text().splitlines()]
    return [(e["event"], e.get("value", e.get("seconds")), e["autopilot_s"]) for e in events if "event" in e]


def test_a_small_campaign_against_arducopter_sitl_and_a_flight_flown_again_the_same(tmp_path):
    proc = _campaign(tmp_path / "c", "--flights", "4")
    report = json.loads((tmp_path / "c" / "campaign.json").read_text())
    print(proc.stdout, proc.stderr[-3000:], json.dumps(report["by_outcome"]), json.dumps(report["measures"]))
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert report["flights"] == 4 and report["flights_with_violations"] == 0, report["violations"]
    assert "not flown" not in report["by_outcome"]
    classes = set(report["by_fault_class"]) - {"none"}
    assert {"battery", "gps", "outage", "loss", "garbage", "pilot", "failsafe", "wind"} <= classes, classes
    records = {}
    for folder in sorted((tmp_path / "c" / "flights").iterdir()):
        record = json.loads((folder / "result.json").read_text())
        records[record["flight"]["number"]] = record
        # What was drawn was done, at its time of the autopilot's clock (the ground station reads it ten times
        # a wall second: a second of SITL's at speed-up 10), while the flight lasted.
        ended = max(t for *_, t in _caused(folder)) if _caused(folder) else 0.0
        for spec in record["flight"]["faults"]:
            fault = parse_fault(spec)
            if fault.at is None or fault.at > ended:
                continue
            assert any(k == fault.kind and abs(t - fault.at) < 1.5 for k, _, t in _caused(folder)), (spec, folder)
        assert record["summary"]["result"] in ("completed", "aborted"), record
        # The flight's parameters (the failsafe's, the wind's) were SITL's own, from its second defaults file.
        if record["flight"]["params"]:
            kept = (folder / "sitl" / "flight.parm").read_text().split()
            assert all(p.split("=")[0] in kept for p in record["flight"]["params"]), (kept, record["flight"])
    # A battery drawn to critical ends in the executive's LAND, measured from the tlog.
    assert report["measures"]["critical_to_land_ms"]["n"] >= 1
    # Flight 2 (GPS lost, an outage, garbage, the pilot) flown again by the command its record gives.
    again = shlex.split(records[2]["command"])
    assert again[:2] == ["bt-exec", "campaign"] and "--only" in again
    proc2 = subprocess.run([sys.executable, "-m", "executive.cli", *again[1:-2], "-o", str(tmp_path / "again")],
                           capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc2.returncode == 0, proc2.stderr[-3000:]
    first = records[2]
    second = json.loads((tmp_path / "again" / "flights" / "000002" / "result.json").read_text())
    assert second["flight"] == first["flight"]
    assert second["violations"] == [] and second["summary"]["result"] == first["summary"]["result"]
    assert second["summary"]["emergencies"] == first["summary"]["emergencies"]
    before = _caused(tmp_path / "c" / "flights" / "000002")
    after = _caused(tmp_path / "again" / "flights" / "000002")
    assert [(k, v) for k, v, _ in before] == [(k, v) for k, v, _ in after]
    assert all(abs(a - b) < 1.5 for (*_, a), (*_, b) in zip(before, after)), (before, after)
