"""`bt-exec sim` as a process, and `--sim` starting it for a run."""

import json
import signal
import subprocess
import sys

import pytest
import serial

from tests.conftest import ROOT
from tests.executive.sim.client import Gcs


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


def _children(pid):
    from pathlib import Path
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:  # ppid
            out.append(int(stat.parent.name))
    return out


def _running(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


@pytest.mark.slow  # a flight
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc to find the simulator child")
def test_the_simulator_child_dies_with_a_killed_parent():
    # Once, after kill -9 of `bt-exec ... --sim`, the simulator ran on forever.
    import os
    import time
    run = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", "missions/survey.yaml", "--sim"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    children = []
    try:
        deadline = time.monotonic() + 30
        while not children and time.monotonic() < deadline:
            children = _children(run.pid)
            time.sleep(0.1)
        assert children, "no simulator child"
        time.sleep(3)  # flying: the simulator has said all it says on its pipes
        run.kill()
        run.wait()
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(_running(c) for c in children):
            time.sleep(0.1)
        assert not [c for c in children if _running(c)], "the simulator outlived its killed parent"
    finally:
        if run.poll() is None:
            run.kill()
        for c in children:
            if _running(c):
                os.kill(c, signal.SIGKILL)
