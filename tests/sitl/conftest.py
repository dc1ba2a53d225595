"""Real autopilots for the tests marked ``sitl``: ArduCopter SITL and PX4 SITL (SIH).

Each test starts its own ArduCopter from ``../shared/ardupilot-sitl/`` (or the
folder ``$BTEXEC_SITL`` names, holding ``arducopter`` and ``copter.parm``) in a
temporary folder, on free TCP ports, at speed-up 10 with ``-w`` (a fresh
vehicle), and stops it by its process id. The PX4 tests start PX4 from
``../shared/px4-sitl/`` (or ``$BTEXEC_PX4``) with its launcher, in a temporary
folder (a fresh vehicle), with an instance number no other PX4 on the machine
holds, at speed-up 10. Without a package its tests are skipped with one line
saying where it looked.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time
from collections import deque
from pathlib import Path

import pytest

from executive.campaign.arducopter_sitl import ArduCopterSitl, stop_process, wait_started
from executive.mavlink.mavutil_v2 import mavutil
from tests.conftest import ROOT

M = mavutil.mavlink
SITL_DIR = Path(os.environ.get("BTEXEC_SITL") or ROOT.parent / "shared" / "ardupilot-sitl")
ARDUCOPTER = SITL_DIR / "arducopter"
SPEEDUP = 10
HOME = (-30.0722, -51.1200, 10.0)

pytestmark = pytest.mark.sitl


PX4_DIR = Path(os.environ.get("BTEXEC_PX4") or ROOT.parent / "shared" / "px4-sitl")
PX4_LAUNCHER = PX4_DIR / "run-px4-sih.sh"
NO_ARDUCOPTER = (f"ArduCopter SITL not found at {ARDUCOPTER} (set BTEXEC_SITL to a folder with arducopter and "
                 "copter.parm)")
NO_PX4 = f"PX4 SITL not found at {PX4_LAUNCHER} (set BTEXEC_PX4 to a folder with run-px4-sih.sh and bin/px4)"


def pytest_collection_modifyitems(config, items):
    here = Path(__file__).parent
    for item in items:
        if Path(item.fspath).is_relative_to(here):
            item.add_marker(pytest.mark.sitl)
            wants = set(item.fixturenames)
            which = getattr(item, "callspec", None) and item.callspec.params.get("autopilot")
            needs_px4 = "px4" in wants or which == "px4"
            needs_arducopter = "arducopter" in wants or which == "arducopter"
            if needs_arducopter and not os.access(ARDUCOPTER, os.X_OK):
                item.add_marker(pytest.mark.skip(reason=NO_ARDUCOPTER))
            if needs_px4 and not os.access(PX4_LAUNCHER, os.X_OK):
                item.add_marker(pytest.mark.skip(reason=NO_PX4))


class Sitl(ArduCopterSitl):
    """ArduCopter SITL from SITL_DIR, on a free base port, in ``workdir`` (the campaign's launcher)."""

    def __init__(self, workdir: Path, home=HOME, speedup=SPEEDUP, params: dict | None = None):
        super().__init__(workdir, home, speedup, params, SITL_DIR)

    def relay(self):
        from tests.sitl.relay import Relay
        return Relay(self.base)


@pytest.fixture
def arducopter(tmp_path):
    yield from _running(Sitl(tmp_path))


def _udp_free(port: int, host: str = "0.0.0.0") -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def _free_px4_instance() -> int:
    """An instance number no PX4 on this machine holds (its /tmp/px4_lock-N), with its UDP ports free."""
    import fcntl
    for n in range(10):
        lock = Path(f"/tmp/px4_lock-{n}")
        if lock.exists():
            with open(lock, "a") as f:
                try:
                    fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    fcntl.flock(f, fcntl.LOCK_UN)
                except OSError:
                    continue  # a running PX4 holds it
        if all(_udp_free(p) for p in (14540 + n, 14580 + n, 18570 + n, 14280 + n, 13030 + n, 19450 + n)):
            return n
    raise RuntimeError("no free PX4 instance (0-9)")


class Px4:
    """PX4 SITL with its SIH quadrotor, from the package's launcher, in ``workdir``."""

    kind = "px4"

    def __init__(self, workdir: Path, home=HOME, speedup=SPEEDUP, params: dict | None = None):
        self.instance = _free_px4_instance()
        self.sysid = self.instance + 1
        self.api_port = 14540 + self.instance    # PX4 sends its "Onboard" link here: the executive's
        self.api_in_port = 14580 + self.instance  # ... and listens here (a relay sends here)
        self.url = f"udpin:127.0.0.1:{self.api_port}"
        self.gcs_url = f"udpout:127.0.0.1:{18570 + self.instance}"  # its GCS link, taken by who sends first
        self.workdir = workdir / f"px4-{self.instance}"
        self.speedup = speedup
        self.home = home
        self.log_path = workdir / "px4.log"
        self._log = open(self.log_path, "w")
        self._env = dict(os.environ, PX4_SIM_SPEED_FACTOR=str(speedup), PX4_HOME_LAT=str(home[0]),
                         PX4_HOME_LON=str(home[1]), PX4_HOME_ALT=str(home[2]), PX4_PARAM_SDLOG_MODE="-1")
        for name, value in (params or {}).items():
            self._env[f"PX4_PARAM_{name}"] = str(value)
        self.boots = 1
        self._launch()

    def _launch(self) -> None:
        self.proc = subprocess.Popen([str(PX4_LAUNCHER), str(self.instance), str(self.workdir)], env=self._env,
                                     stdout=self._log, stderr=subprocess.STDOUT, start_new_session=True)
        wait_started(self.proc, self.log_path, "Startup script returned successfully", 30, "PX4 SITL")

    def power_cycle(self) -> None:
        """PX4 stopped and started again on the same instance and working folder (its parameters and stored
        mission kept), as a Pixhawk that browned out: PX4 SITL refuses MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
        (COMMAND_ACK DENIED, seen on this build), so this is the only reboot it has."""
        stop_process(self.proc, grace_s=10)
        self._log.close()
        self.log_path = self.log_path.with_name(f"px4-boot{self.boots + 1}.log")
        self._log = open(self.log_path, "w")
        self._launch()
        self.boots += 1

    def relay(self):
        from tests.sitl.relay import UdpRelay
        return UdpRelay(self.api_in_port)

    def stop(self) -> None:
        stop_process(self.proc, grace_s=10)
        self._log.close()


def _running(sitl):
    try:
        yield sitl
    finally:
        sitl.stop()


@pytest.fixture
def px4(tmp_path):
    yield from _running(Px4(tmp_path))


@pytest.fixture(params=["arducopter", "px4"])
def autopilot(request, tmp_path):
    """The same scenario on each real autopilot: ArduCopter SITL, then PX4 SITL."""
    yield from _running(Sitl(tmp_path) if request.param == "arducopter" else Px4(tmp_path))


# ATTITUDE, ATTITUDE_QUATERNION, LOCAL_POSITION_NED, GLOBAL_POSITION_INT, SERVO_OUTPUT_RAW, ATTITUDE_TARGET,
# POSITION_TARGET_LOCAL_NED, HIGHRES_IMU, VFR_HUD, ALTITUDE, ESTIMATOR_STATUS, VIBRATION, ODOMETRY, UTM_GLOBAL_POSITION
PX4_UNREAD_STREAMS = (30, 31, 32, 33, 36, 83, 85, 105, 74, 141, 230, 241, 331, 340)


# What the tests read from a ground station's link.
KEPT_TYPES = {"HEARTBEAT", "COMMAND_ACK", "PARAM_VALUE", "STATUSTEXT", "SYS_STATUS", "BATTERY_STATUS",
              "EXTENDED_SYS_STATE", "HOME_POSITION", "MISSION_CURRENT", "MISSION_ITEM_REACHED", "MISSION_REQUEST",
              "MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM"}


class GroundStation:
    """A second connection (ArduCopter's SERIAL1, PX4's GCS link), the way Mission Planner or QGroundControl
    would use it: it sends HEARTBEAT at 1 Hz and reads its link all the time."""

    def __init__(self, url: str):
        self._closed = False
        self.conn = mavutil.mavlink_connection(url, source_system=255, source_component=190,
                                               autoreconnect=True)
        self.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = None
        end = time.monotonic() + 20
        while hb is None and time.monotonic() < end:  # PX4 also sends UNKNOWN_<id> from sysid 0
            m = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if m is not None and m.get_srcComponent() == 1 and m.autopilot != M.MAV_AUTOPILOT_INVALID:
                hb = m
            elif m is None:
                self.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert hb is not None, "no HEARTBEAT on the ground station's port"
        self.target = (hb.get_srcSystem(), hb.get_srcComponent())
        self.px4 = hb.autopilot == M.MAV_AUTOPILOT_PX4
        # A ground station says it is there at 1 Hz: PX4 refuses to arm once it has lost its GCS.
        self._stop = threading.Event()
        self._lock = threading.Lock()
        threading.Thread(target=self._heartbeats, daemon=True, name="gcs-heartbeat").start()
        # The link is read all the time, as a ground station does: a socket left unread while a test waits
        # fills with old messages (PX4's GCS link sends ~3 300 a wall second at speed-up 10), and an answer
        # then comes too late. What tests read is kept, in order, for recv().
        self._inbox: deque = deque(maxlen=5000)
        self.latest: dict[str, object] = {}  # the last message of every type, whatever recv() keeps
        self.texts: deque = deque(maxlen=200)  # every STATUSTEXT, whatever recv() passed over
        self._arrived = threading.Condition()
        threading.Thread(target=self._read, daemon=True, name="gcs-reader").start()
        if self.px4:  # turn off the 50 Hz streams no test reads, as a GCS may
            for msg_id in PX4_UNREAD_STREAMS:
                self.conn.mav.command_long_send(*self.target, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, -1,
                                                0, 0, 0, 0, 0)

    def _heartbeats(self) -> None:
        while not self._stop.wait(1.0):
            with self._lock:
                try:
                    self.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                except OSError:
                    return

    def _read(self) -> None:
        while not self._stop.is_set():
            try:
                m = self.conn.recv_match(blocking=True, timeout=0.2)
            except Exception:  # closed under it by close()
                return
            if m is not None and m.get_srcComponent() == self.target[1]:
                self.latest[m.get_type()] = m
                if m.get_type() == "STATUSTEXT":
                    self.texts.append(m.text)
            if m is not None and m.get_type() in KEPT_TYPES:
                with self._arrived:
                    self._inbox.append(m)
                    self._arrived.notify_all()

    def recv(self, kind, timeout=5.0, cond=lambda m: True):
        """The next message of ``kind`` (a name or a list) meeting ``cond``; others before it are passed over."""
        kinds = {kind} if isinstance(kind, str) else set(kind)
        end = time.monotonic() + timeout
        with self._arrived:
            while True:
                while self._inbox:
                    m = self._inbox.popleft()
                    if m.get_type() in kinds and cond(m):
                        return m
                left = end - time.monotonic()
                if left <= 0:
                    return None
                self._arrived.wait(left)

    def set_param(self, name: str, value: float) -> float | None:
        self.conn.mav.param_set_send(*self.target, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
        m = self.recv("PARAM_VALUE", 5, lambda m: m.param_id == name)
        return None if m is None else m.param_value

    def get_param(self, name: str) -> float | None:
        self.conn.mav.param_request_read_send(*self.target, name.encode(), -1)
        m = self.recv("PARAM_VALUE", 5, lambda m: m.param_id == name)
        return None if m is None else m.param_value

    def set_mode(self, name: str) -> int | None:
        """DO_SET_MODE as a ground station sends it; the (last) COMMAND_ACK's result."""
        if self.px4:
            params = mavutil.px4_map[name]  # (base mode, main mode, sub mode)
        else:
            params = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mavutil.mode_mapping_byname(M.MAV_TYPE_QUADROTOR)[name], 0)
        self.conn.mav.command_long_send(*self.target, M.MAV_CMD_DO_SET_MODE, 0, *params, 0, 0, 0, 0)
        ack = self.recv("COMMAND_ACK", 5, lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
        if ack is not None and self.px4:  # PX4 acks twice: ACCEPTED, then the real result
            ack = self.recv("COMMAND_ACK", 0.5, lambda m: m.command == M.MAV_CMD_DO_SET_MODE) or ack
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

    def reposition(self, lat: float, lon: float, alt_m: float) -> int | None:
        """MAV_CMD_DO_REPOSITION (COMMAND_INT, altitude above home), switching to the autopilot's guided mode
        (MAV_DO_REPOSITION_FLAGS_CHANGE_MODE), as a GCS's "fly here" does; the COMMAND_ACK's result."""
        self.conn.mav.command_int_send(*self.target, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_REPOSITION,
                                       0, 0, -1, M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, float("nan"),
                                       round(lat * 1e7), round(lon * 1e7), alt_m)
        ack = self.recv("COMMAND_ACK", 5, lambda m: m.command == M.MAV_CMD_DO_REPOSITION)
        return None if ack is None else ack.result

    def upload_mission(self, points: list[tuple[float, float, float]], home_slot: bool) -> int | None:
        """A mission of its own uploaded as QGroundControl does (MISSION_COUNT, each MISSION_ITEM_INT asked for, the
        MISSION_ACK): a NAV_WAYPOINT at each (lat, lon, altitude above home), then RTL; with ``home_slot``
        (ArduPilot) item 0 is home. The MISSION_ACK's type, or None if none came."""
        items = [(M.MAV_CMD_NAV_WAYPOINT, lat, lon, alt) for lat, lon, alt in points]
        items.append((M.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0))
        if home_slot:
            items.insert(0, (M.MAV_CMD_NAV_WAYPOINT, points[0][0], points[0][1], 0.0))
        self.conn.mav.mission_count_send(*self.target, len(items), M.MAV_MISSION_TYPE_MISSION)
        end = time.monotonic() + 30
        while time.monotonic() < end:
            m = self.recv(["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], 2,
                          lambda m: getattr(m, "mission_type", 0) == M.MAV_MISSION_TYPE_MISSION
                          and m.target_system == 255)
            if m is None:
                continue
            if m.get_type() == "MISSION_ACK":
                return m.type
            command, lat, lon, alt = items[m.seq]
            # Item 0 of ArduPilot is home (absolute altitude); RTL has no position: QGroundControl's frame
            # MISSION (PX4 SITL answered this upload MAV_MISSION_UNSUPPORTED with RTL in a global frame).
            frame = (M.MAV_FRAME_GLOBAL if home_slot and m.seq == 0 else M.MAV_FRAME_MISSION
                     if command == M.MAV_CMD_NAV_RETURN_TO_LAUNCH else M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
            self.conn.mav.mission_item_int_send(*self.target, m.seq, frame, command, 0, 1, 0, 0, 0, 0,
                                                round(lat * 1e7), round(lon * 1e7), alt, M.MAV_MISSION_TYPE_MISSION)
        return None

    def set_current(self, seq: int) -> None:
        """MISSION_SET_CURRENT, as a ground station's "set as current item" sends it (ArduCopter 4.1 does not know
        MAV_CMD_DO_SET_MISSION_CURRENT; PX4 takes both)."""
        self.conn.mav.mission_set_current_send(*self.target, seq)

    def request_stream(self, msg_id: int, hz: float) -> None:
        self.conn.mav.command_long_send(*self.target, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz,
                                        0, 0, 0, 0, 0)

    def close(self) -> None:
        """Stop its heartbeat and close its link (once: a test may close it before the autopilot stops)."""
        self._stop.set()
        with self._lock:
            if not self._closed:
                self._closed = True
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
