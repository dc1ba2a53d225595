"""Real ArduCopter (ArduPilot's firmware as SITL) for the tests marked ``sitl``.

Each test starts its own ArduCopter from ``../shared/ardupilot-sitl/`` (or the
folder ``$BTEXEC_SITL`` names, holding ``arducopter`` and ``copter.parm``) in a
temporary folder, on free TCP ports, at speed-up 10 with ``-w`` (a fresh
vehicle), and stops it by its process id. Without the binary every test here
is skipped with one line saying where it looked.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from tests.conftest import ROOT

M = mavutil.mavlink
SITL_DIR = Path(os.environ.get("BTEXEC_SITL") or ROOT.parent / "shared" / "ardupilot-sitl")
ARDUCOPTER = SITL_DIR / "arducopter"
SPEEDUP = 10
HOME = (-30.0722, -51.1200, 10.0)

pytestmark = pytest.mark.sitl


def pytest_collection_modifyitems(config, items):
    here = Path(__file__).parent
    for item in items:
        if Path(item.fspath).is_relative_to(here):
            item.add_marker(pytest.mark.sitl)
            if not os.access(ARDUCOPTER, os.X_OK):
                item.add_marker(pytest.mark.skip(
                    reason=f"ArduCopter SITL not found at {ARDUCOPTER} (set BTEXEC_SITL to a folder with "
                           "arducopter and copter.parm)"))


def _free_base_port() -> int:
    """A base port whose SERIAL0..2 ports (base, base+2, base+3) are all free."""
    for _ in range(50):
        with socket.socket() as s:
            s.bind(("0.0.0.0", 0))  # SITL listens on all addresses
            base = s.getsockname()[1]
        if base + 3 > 65535:
            continue
        ok = True
        for port in (base + 2, base + 3):
            with socket.socket() as s:
                try:
                    s.bind(("0.0.0.0", port))
                except OSError:
                    ok = False
        if ok:
            return base
    raise RuntimeError("no free base port")


class Sitl:
    def __init__(self, workdir: Path, home=HOME, speedup=SPEEDUP):
        self.base = _free_base_port()
        self.url = f"tcp:127.0.0.1:{self.base}"           # SERIAL0: the executive's
        self.gcs_url = f"tcp:127.0.0.1:{self.base + 2}"   # SERIAL1: a ground station's
        self.workdir = workdir
        self.speedup = speedup
        self.home = home
        self.log_path = workdir / "arducopter.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [str(ARDUCOPTER), "--model", "+", "--speedup", str(speedup), "--base-port", str(self.base),
             "-I", "0", "--defaults", str(SITL_DIR / "copter.parm"), "-w",
             "--home", ",".join(str(v) for v in (*home, 0)), "--disable-fgview"],
            cwd=workdir, stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)
        end = time.monotonic() + 20
        while "Waiting for connection" not in self.log_path.read_text():
            if self.proc.poll() is not None or time.monotonic() > end:
                raise RuntimeError(f"ArduCopter SITL did not start: {self.log_path.read_text()[-2000:]}")
            time.sleep(0.05)

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self._log.close()


@pytest.fixture
def arducopter(tmp_path):
    sitl = Sitl(tmp_path)
    yield sitl
    sitl.stop()


class GroundStation:
    """A second connection (SERIAL1), the way Mission Planner or QGroundControl would use it."""

    def __init__(self, url: str):
        self.conn = mavutil.mavlink_connection(url, source_system=255, source_component=190,
                                               autoreconnect=True)
        self.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert self.conn.wait_heartbeat(timeout=20) is not None, "no HEARTBEAT on the ground station's port"
        self.target = (self.conn.target_system, self.conn.target_component)

    def recv(self, kind, timeout=5.0, cond=lambda m: True):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.conn.recv_match(type=kind, blocking=True, timeout=0.2)
            if m is not None and cond(m):
                return m
        return None

    def set_param(self, name: str, value: float) -> float | None:
        self.conn.mav.param_set_send(*self.target, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
        m = self.recv("PARAM_VALUE", 5, lambda m: m.param_id == name)
        return None if m is None else m.param_value

    def get_param(self, name: str) -> float | None:
        self.conn.mav.param_request_read_send(*self.target, name.encode(), -1)
        m = self.recv("PARAM_VALUE", 5, lambda m: m.param_id == name)
        return None if m is None else m.param_value

    def set_mode(self, name: str) -> int | None:
        number = mavutil.mode_mapping_byname(M.MAV_TYPE_QUADROTOR)[name]
        self.conn.mav.command_long_send(*self.target, M.MAV_CMD_DO_SET_MODE, 0,
                                        M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, number, 0, 0, 0, 0, 0)
        ack = self.recv("COMMAND_ACK", 5, lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
        return None if ack is None else ack.result

    def hold_sticks(self, seconds: float, throttle: int = 1500) -> None:
        """A pilot holding the sticks centred (RC_CHANNELS_OVERRIDE at 10 Hz): LOITER then holds altitude.

        SITL's own simulated RC sits at minimum throttle, so without this LOITER descends and lands.
        """
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.conn.mav.rc_channels_override_send(*self.target, 1500, 1500, throttle, 1500, 0, 0, 0, 0)
            time.sleep(0.1)
        self.conn.mav.rc_channels_override_send(*self.target, 0, 0, 0, 0, 0, 0, 0, 0)  # release

    def request_stream(self, msg_id: int, hz: float) -> None:
        self.conn.mav.command_long_send(*self.target, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz,
                                        0, 0, 0, 0, 0)

    def close(self) -> None:
        self.conn.close()


@pytest.fixture
def ground_station():
    made = []

    def make(sitl: Sitl) -> GroundStation:
        g = GroundStation(sitl.gcs_url)
        made.append(g)
        return g

    yield make
    for g in made:
        g.close()


def bt_exec(*args, timeout=240, cwd=ROOT):
    """Run a bt-exec process; (exit code, the --json summary or None, stderr)."""
    proc = subprocess.run([sys.executable, "-m", "executive.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)
    summary = None
    for line in reversed(proc.stdout.strip().splitlines()):
        try:
            summary = json.loads(line)
            break
        except ValueError:
            continue
    return proc.returncode, summary, proc.stderr


def start_bt_exec(*args, cwd=ROOT):
    return subprocess.Popen([sys.executable, "-m", "executive.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd)


def summary_of(proc, timeout=240):
    out, err = proc.communicate(timeout=timeout)
    summary = None
    for line in reversed(out.strip().splitlines()):
        try:
            summary = json.loads(line)
            break
        except ValueError:
            continue
    return proc.returncode, summary, err
