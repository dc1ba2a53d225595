"""`bt-exec sim` as a process, and `--sim` starting it for a run."""

import json
import signal
import subprocess
import sys

import pytest
import serial

from tests.conftest import ROOT
from tests.sim.client import Gcs


def _start(*args):
    proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "sim", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=ROOT)
    return proc, proc.stdout.readline().strip()


@pytest.mark.slow  # a simulator process
def test_sim_on_an_ephemeral_udp_port_runs_until_stopped():
    proc, line = _start("--listen", "udpin:127.0.0.1:0")
    try:
        assert line.startswith("listening on udpin:127.0.0.1:")
        port = int(line.split()[2].rstrip(":").rsplit(":", 1)[1])
        assert line.endswith(f"connect with --connect udpout:127.0.0.1:{port}")
        assert port != 0
        g = Gcs(port)
        assert g.wait("HEARTBEAT", 3, lambda m: m.autopilot == 3 and m.type == 2) is not None
        g.close()
        assert proc.poll() is None
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(10) == 0


@pytest.mark.slow  # a simulator process
def test_sim_on_a_pty():
    proc, line = _start("--pty")
    try:
        assert line.startswith("pty /dev/")
        device = line.split()[1].rstrip(":")
        assert line.endswith(f"connect with --connect {device} --baud 921600")
        port = serial.Serial(device, 921600, timeout=2)
        data = port.read(64)
        assert b"\xfd" in data  # MAVLink 2 heartbeats arrive on the serial side
        port.close()
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(10)


def test_bad_fault_is_exit_2():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "sim", "--fault", "warp:9"],
                          capture_output=True, text=True, cwd=ROOT, timeout=20)
    assert proc.returncode == 2 and "unknown kind 'warp'" in proc.stderr


@pytest.mark.slow  # a simulator process
def test_run_with_sim_flies_the_mission():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", str(ROOT / "missions" / "inspect.yaml"), "--sim",
                           "--speedup", "30", "--json", "-q"], capture_output=True, text=True, cwd=ROOT, timeout=100)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(proc.stdout)
    assert summary["result"] == "completed" and summary["pois_reached"] == 4
