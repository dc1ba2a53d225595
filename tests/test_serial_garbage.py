"""A noisy serial line (issue 13): the survey over the simulator's pty with random bytes and corrupted frames
among the real ones. No crash, the telemetry stays right, and the bad frames are counted in the log."""

import json
import subprocess
import sys

import pytest

from executive.mission.geodesy import distance_m
from executive.sim.process import SimProcess
from tests.conftest import ROOT, read_trace

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]
HOME = (-30.0720, -51.1200)


def test_the_survey_flies_through_serial_garbage_and_counts_the_bad_frames(tmp_path):
    trace, log = tmp_path / "sim.jsonl", tmp_path / "flight.jsonl"
    sim = SimProcess(["--pty", "--fault", "garbage:0.05", "--seed", "3", "--speedup", "20", "--gps-delay", "5",
                      "--full-telemetry", "--trace", str(trace)])
    try:
        proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                               "--connect", sim.url, "--baud", "921600", "--json", "--log", str(log)],
                              capture_output=True, text=True, cwd=ROOT, timeout=170)
    finally:
        sim.stop()
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert proc.returncode == 0 and summary["result"] == "completed", (summary, proc.stderr[-2000:])
    assert summary["pois_reached"] == 10 and summary["emergencies"] == []
    records = read_trace(trace)
    garbage = next(r for r in records if r.get("event") == "garbage")
    assert garbage["noise_bursts"] > 50 and garbage["corrupted"] > 50
    # Every corrupted frame and most noise bursts are a bad frame to pymavlink; the count is in the summary,
    # in the log's telemetry as it grew, and in the link's last line.
    assert summary["bad_frames"] >= garbage["corrupted"] * 0.8, (summary["bad_frames"], garbage)
    with open(log) as lines:
        lines = [json.loads(line) for line in lines]
    counts = [r["telemetry"]["bad_frames"] for r in lines if "bad_frames" in r.get("telemetry", {})]
    assert counts == sorted(counts) and counts[-1] <= summary["bad_frames"] and len(counts) > 10
    # Taken once, when the link closed: the printed summary, the log's summary and the link's line agree.
    assert next(r["summary"] for r in lines if "summary" in r)["bad_frames"] == summary["bad_frames"]
    closing = [line for line in proc.stderr.splitlines() if "link closed:" in line]
    assert len(closing) == 1 and closing[0].endswith(f"{summary['bad_frames']} bad frames"), closing
    print(f"garbage: {garbage}, bad frames {summary['bad_frames']}, link: {proc.stderr.splitlines()[-1]}")
    # Nothing a corrupted frame could have said was believed: every position, altitude, battery and mode the
    # executive saw is one the simulator could have sent, and it ended where the simulator landed.
    # The log keeps only the fields that changed (a tick can move lat and not lon), so each record is checked
    # as it folds into the telemetry seen so far.
    seen = {}
    for r in lines:
        t = r.get("telemetry", {})
        seen.update(t)
        if ("lat_deg" in t or "lon_deg" in t) and seen.get("lat_deg") is not None and seen.get("lon_deg") is not None:
            assert distance_m(HOME[0], HOME[1], seen["lat_deg"], seen["lon_deg"]) < 1500, t
        if t.get("relative_alt_m") is not None:
            assert -5 < t["relative_alt_m"] < 150, t
        if t.get("battery_remaining_pct") is not None:
            assert 0 <= t["battery_remaining_pct"] <= 100, t
        if t.get("mode") is not None:
            assert t["mode"] in {"STABILIZE", "GUIDED", "AUTO", "LOITER", "RTL", "LAND"}, t
    final = seen
    landed = [r for r in records if r.get("event") == "landed"][-1]
    assert final["armed"] is False and distance_m(landed["lat"], landed["lon"], final["lat_deg"],
                                                  final["lon_deg"]) < 3
