"""After kill -9 mid-flight, the JSON-lines log and the tlog are readable up to the last tick (issue 13)."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from tests.conftest import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.timeout(120)]


def test_kill_9_mid_flight_leaves_both_logs_whole_to_the_last_tick(tmp_path):
    log, tlog = tmp_path / "flight.jsonl", tmp_path / "flight.tlog"
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", "missions/survey.yaml", "--sim",
                             "--speedup", "10", "--log", str(log), "--tlog", str(tlog), "-q"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        end = time.monotonic() + 90
        seen = None
        while time.monotonic() < end and seen is None:
            time.sleep(0.2)
            if log.exists():
                for line in log.read_text().splitlines():
                    if '"MonitorMission' in line and "1/10 PoIs reached" in line:
                        seen = json.loads(line)
        assert seen is not None, "the survey never reached its first PoI"
        time.sleep(1.0)
        killed_at = time.time()
        os.killpg(proc.pid, signal.SIGKILL)  # bt-exec and its simulator, mid-flight
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    lines = log.read_text().splitlines()
    records = [json.loads(line) for line in lines]  # every line whole
    assert log.read_text().endswith("\n")
    last = records[-1]
    assert last["tick"] > seen["tick"] and "summary" not in last
    assert killed_at - last["time"] < 1.0  # the ticks of the last second are there (10 Hz, or sooner on change)
    packets = []
    reader = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    while (m := reader.recv_msg()) is not None:
        packets.append(m)
    assert len(packets) > 100 and not [m for m in packets if m.get_type() == "BAD_DATA"]
    assert killed_at - packets[-1]._timestamp < 0.5
