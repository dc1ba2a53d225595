"""A ground station on an autopilot's second port (ArduCopter's SERIAL1, PX4's GCS link), the way Mission Planner
or QGroundControl would use it: heartbeats at 1 Hz, its link read all the time, parameters, modes, a mission of its
own, sticks, and an autopilot's battery forced low through its own parameters."""

from __future__ import annotations

import socket
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from executive.mavlink.mavutil_v2 import mavutil

M = mavutil.mavlink


# ATTITUDE, ATTITUDE_QUATERNION, LOCAL_POSITION_NED, GLOBAL_POSITION_INT, SERVO_OUTPUT_RAW, ATTITUDE_TARGET,
# POSITION_TARGET_LOCAL_NED, HIGHRES_IMU, VFR_HUD, ALTITUDE, ESTIMATOR_STATUS, VIBRATION, ODOMETRY, UTM_GLOBAL_POSITION
PX4_UNREAD_STREAMS = (30, 31, 32, 33, 36, 83, 85, 105, 74, 141, 230, 241, 331, 340)


# What recv() keeps of what the link brings (the rest: only the last of each type, in `latest`).
KEPT_TYPES = {"HEARTBEAT", "COMMAND_ACK", "PARAM_VALUE", "STATUSTEXT", "SYS_STATUS", "BATTERY_STATUS",
              "EXTENDED_SYS_STATE", "HOME_POSITION", "MISSION_CURRENT", "MISSION_ITEM_REACHED", "MISSION_REQUEST",
              "MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM"}


class GroundStation:
    """A second connection (ArduCopter's SERIAL1, PX4's GCS link), the way Mission Planner or QGroundControl
    would use it: it sends HEARTBEAT at 1 Hz and reads its link all the time."""

    def __init__(self, url: str, wait_s: float = 30.0):
        self._closed = False
        if url.startswith("tcp:"):  # ArduCopter binds SERIAL1 once a client is on SERIAL0: until then it refuses
            host, port = url.split(":")[1:]
            end = time.monotonic() + wait_s
            while True:
                try:  # a plain probe: pymavlink's own retries print to stdout and give up after a few
                    socket.create_connection((host, int(port)), timeout=1).close()
                    break
                except OSError:
                    if time.monotonic() > end:
                        raise RuntimeError(f"nothing listens on the ground station's port {url}") from None
                    time.sleep(0.2)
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
        if hb is None:
            self.conn.close()
            raise RuntimeError(f"no HEARTBEAT on the ground station's port {url}")
        self.target = (hb.get_srcSystem(), hb.get_srcComponent())
        self.px4 = hb.autopilot == M.MAV_AUTOPILOT_PX4
        # A ground station says it is there at 1 Hz: PX4 refuses to arm once it has lost its GCS.
        self._stop = threading.Event()
        self._lock = threading.Lock()
        threading.Thread(target=self._heartbeats, daemon=True, name="gcs-heartbeat").start()
        # The link is read all the time, as a ground station does: a socket left unread while a test waits
        # fills with old messages (PX4's GCS link sends ~3 300 a wall second at speed-up 10), and an answer
        # then comes too late. What tests read is kept, in order, for recv().
        self._inbox: deque[Any] = deque(maxlen=5000)
        self.latest: dict[str, object] = {}  # the last message of every type, whatever recv() keeps
        self.texts: deque[str] = deque(maxlen=200)  # every STATUSTEXT, whatever recv() passed over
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

    def recv(self, kind: str | list[str], timeout: float = 5.0, cond: Callable[[Any], bool] = lambda m: True) -> Any:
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
                return int(m.type)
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

    def force_battery_low(self, pct: float) -> dict[str, float]:
        """Make the autopilot's own battery reading fall to ``pct`` % in flight, through its parameters, as a
        ground station can; what was set.

        ArduPilot computes the remaining charge from the mAh consumed against BATT_CAPACITY (BATTERY_STATUS
        ``current_consumed``), so a capacity of consumed / (1 - pct/100) reads ``pct`` % at once. PX4's SIH
        battery drains while armed to SIM_BAT_MIN_PCT (50 % by default, in SIM_BAT_DRAIN seconds for 100 %), so
        lowering that floor is its pack running low, at its drain rate. RuntimeError where it did not take."""
        if self.px4:
            if self.set_param("SIM_BAT_MIN_PCT", pct) is None:
                raise RuntimeError("PX4 did not answer PARAM_SET SIM_BAT_MIN_PCT")
            return {"SIM_BAT_MIN_PCT": pct}
        self.request_stream(M.MAVLINK_MSG_ID_BATTERY_STATUS, 4)
        status = self.recv("BATTERY_STATUS", 10, lambda m: m.current_consumed > 0)
        if status is None:
            raise RuntimeError("no BATTERY_STATUS with a charge consumed on the ground station's link")
        capacity = status.current_consumed / (1 - pct / 100.0)
        if self.set_param("BATT_CAPACITY", capacity) is None:
            raise RuntimeError("ArduCopter did not answer PARAM_SET BATT_CAPACITY")
        return {"BATT_CAPACITY": capacity, "consumed_mah": float(status.current_consumed)}

    def close(self) -> None:
        """Stop its heartbeat and close its link (once: a test may close it before the autopilot stops)."""
        self._stop.set()
        with self._lock:
            if not self._closed:
                self._closed = True
                self.conn.close()
