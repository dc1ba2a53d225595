"""The simulated autopilot: commands, telemetry streams, faults, trace.

One loop, one thread: read what arrived, step the vehicle in simulated time
(wall time x speedup), answer, and send the streams that are due. Protocol
timeouts and telemetry rates are wall-clock; only flight and battery speed up.
"""

from __future__ import annotations

import json
import math
import threading
import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import px4
from executive.sim.faults import Fault
from executive.sim.mission_server import MissionServer
from executive.sim.vehicle_model import MODE_NAMES, MODES, Config, VehicleModel

M = mavlink2
SYSID, COMPID = 1, 1

# REQUEST_DATA_STREAM groups, as ArduPilot fills them (the part we simulate).
STREAM_GROUPS = {
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_BATTERY_STATUS, M.MAVLINK_MSG_ID_EKF_STATUS_REPORT),
}
STREAM_GROUPS[M.MAV_DATA_STREAM_ALL] = tuple(m for g in STREAM_GROUPS.values() for m in g)
# Default rates (Hz) for SET_MESSAGE_INTERVAL with interval 0.
DEFAULT_HZ = {M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0, M.MAVLINK_MSG_ID_SYS_STATUS: 2.0}

# ``--full-telemetry``: every stream ArduCopter sends a GCS that asks for all of them, at least at these rates
# (Hz), about 450 messages/s in all, as ArduCopter SITL sends (../shared/ardupilot-sitl/README.md).
FULL_TELEMETRY_HZ = {
    M.MAVLINK_MSG_ID_ATTITUDE: 50, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50, M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 50,
    M.MAVLINK_MSG_ID_VFR_HUD: 50, M.MAVLINK_MSG_ID_RAW_IMU: 50,
    M.MAVLINK_MSG_ID_SCALED_PRESSURE: 25, M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 25, M.MAVLINK_MSG_ID_RC_CHANNELS: 25,
    M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 25,
    M.MAVLINK_MSG_ID_SYS_STATUS: 10, M.MAVLINK_MSG_ID_GPS_RAW_INT: 10, M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 10,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 10, M.MAVLINK_MSG_ID_MISSION_CURRENT: 10,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 10, M.MAVLINK_MSG_ID_SYSTEM_TIME: 10, M.MAVLINK_MSG_ID_POWER_STATUS: 10,
    M.MAVLINK_MSG_ID_VIBRATION: 10, M.MAVLINK_MSG_ID_AHRS: 10, M.MAVLINK_MSG_ID_AHRS2: 10,
    M.MAVLINK_MSG_ID_HOME_POSITION: 1,
}

EKF_GOOD = (M.EKF_ATTITUDE | M.EKF_VELOCITY_HORIZ | M.EKF_VELOCITY_VERT | M.EKF_POS_HORIZ_REL
            | M.EKF_POS_HORIZ_ABS | M.EKF_POS_VERT_ABS | M.EKF_PRED_POS_HORIZ_REL | M.EKF_PRED_POS_HORIZ_ABS)
EKF_NO_GPS = M.EKF_ATTITUDE | M.EKF_VELOCITY_VERT | M.EKF_POS_VERT_ABS | M.EKF_CONST_POS_MODE


class Trace:
    """JSON lines: every message in and out, and vehicle events."""

    def __init__(self, path: Any) -> None:
        self._f = open(path, "w", buffering=1) if path else None
        self._lock = threading.Lock()

    def write(self, record: dict[str, Any]) -> None:
        if self._f is None:
            return
        with self._lock:
            self._f.write(json.dumps(record, default=_plain) + "\n")

    def close(self) -> None:
        if self._f is not None:
            self._f.close()


def _plain(v: Any) -> str:
    if isinstance(v, (bytes, bytearray)):
        return v.decode("utf-8", "replace")
    return str(v)


class SimAutopilot:
    def __init__(self, transport: Any, config: Config | None = None, speedup: float = 1.0,
                 faults: list[Fault] | tuple[Fault, ...] = (), capacity: int = 700, trace_path: Any = None,
                 params: dict[str, float] | None = None, autopilot: str = "ardupilot",
                 full_telemetry: bool = False) -> None:
        self.transport = transport
        self.mav = transport.mav
        self.px4 = autopilot == "px4"
        self.model = VehicleModel(config or Config(), personality=autopilot)
        self.model.params.update(params or {})
        self.speedup = speedup
        self.trace = Trace(trace_path)
        self.server = MissionServer(self._send, self.model, capacity, rng=transport.rng)
        self.intervals: dict[int, float] = {}  # msg id -> seconds (wall)
        self._due: dict[int, float] = {}
        self._next_heartbeat = 0.0
        self._timed = sorted((f for f in faults if f.at is not None), key=lambda f: f.at or 0.0)
        self._odd_acks: dict[int, list[int]] = {}  # MAV_CMD -> the results of its next answers (ack fault)
        for f in faults:
            self._apply_static(f)
        self._boot_wall = time.monotonic()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_mission_current: int | None = None
        self._pending_once: list[Any] = []
        self._text_id = 0
        self._reached_repeats: list[list[float]] = []  # [seq, next sim time, sends left] (PX4)
        self.full_telemetry = full_telemetry
        if full_telemetry:
            for msg_id, full_hz in FULL_TELEMETRY_HZ.items():
                self.intervals.setdefault(msg_id, 1.0 / full_hz)
        if self.px4:
            self.server.legacy_requests = False  # PX4 asks with MISSION_REQUEST_INT
            self.server.home_slot = False
            self.server.store = px4.store
            # PX4 streams its telemetry without being asked (rates here in wall seconds).
            for msg_id, hz in ((M.MAVLINK_MSG_ID_SYS_STATUS, 2.0), (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10.0),
                               (M.MAVLINK_MSG_ID_GPS_RAW_INT, 2.0), (M.MAVLINK_MSG_ID_MISSION_CURRENT, 1.0),
                               (M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5.0), (M.MAVLINK_MSG_ID_HOME_POSITION, 0.5),
                               (M.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0), (M.MAVLINK_MSG_ID_ATTITUDE, 10.0)):
                self.intervals[msg_id] = 1.0 / hz

    # -- faults ----------------------------------------------------------------
    def _apply_static(self, f: Fault) -> None:
        if f.kind == "loss":
            self.transport.loss_in = self.transport.loss_out = f.value
        elif f.kind == "loss-in":
            self.transport.loss_in = f.value
        elif f.kind == "loss-out":
            self.transport.loss_out = f.value
        elif f.kind == "dup":
            self.server.dup_p = float(f.value)
        elif f.kind == "garbage":
            self.transport.garbage = float(f.value)
        elif f.kind == "nack":
            self.server.pending_nack.append(int(f.value))
        elif f.kind == "ack":
            command, result = f.value
            self._odd_acks.setdefault(command, []).append(result)

    def _apply_timed(self) -> None:
        while self._timed and self.model.t >= (self._timed[0].at or 0.0):
            f = self._timed.pop(0)
            value: Any = f.value
            self._event("fault", kind=f.kind, value=f.value)
            if f.kind == "outage":
                self.transport.silent_until = time.monotonic() + value
            elif f.kind == "battery" and self.px4:
                self.model.px4_pct = min(self.model.px4_pct, value)
                self.model.params["SIM_BAT_MIN_PCT"] = min(self.model.params["SIM_BAT_MIN_PCT"], value)
            elif f.kind == "battery":
                self.model.used_ah = max(self.model.used_ah, self.model.cfg.capacity_ah * (1 - value / 100.0))
            elif f.kind == "gps":
                self.model.lose_gps()
            elif f.kind == "push":
                self.model.push_east(value)
            elif f.kind == "mode":
                # The RC pilot's switch; on PX4 its mode names (POSCTL, LOITER...), flown as the model's own.
                result, _ = self.model.set_mode(px4.FLOWN_AS.get(value, value) if self.px4 else value)
                if result != M.MAV_RESULT_ACCEPTED:
                    self._event("fault_mode_refused", mode=value)

    # -- sending -----------------------------------------------------------
    def _send(self, msg: Any) -> bool:
        dropped = self.transport.drops_next()
        name = msg.get_type()
        record = {"wall": time.monotonic(), "sim": round(self.model.t, 3), "dir": "out", "type": name,
                  "fields": _fields(msg)}
        if dropped:
            record["dropped"] = True
        self.trace.write(record)  # before the bytes leave: a test reading the trace sees it first
        self.transport.send(msg, dropped)
        return not dropped

    def _event(self, name: str, **fields: Any) -> None:
        self.trace.write({"wall": time.monotonic(), "sim": round(self.model.t, 3), "event": name, **fields})

    def _text(self, text: str, severity: int = M.MAV_SEVERITY_INFO) -> None:
        if self.px4 and len(text) > 50:  # PX4 splits a long text into chunks under one id
            self._text_id = self._text_id % 65535 + 1
            for n, part in enumerate(px4.chunks(text)):
                self._send(self.mav.statustext_encode(severity, part.encode(), self._text_id, n))
            return
        self._send(self.mav.statustext_encode(severity, text.encode()[:50]))

    def _boot_ms(self) -> int:
        return int((time.monotonic() - self._boot_wall) * 1000) & 0xFFFFFFFF

    # -- telemetry ---------------------------------------------------------
    def _message(self, msg_id: int) -> Any:
        m, mav = self.model, self.mav
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT and self.px4:
            return mav.heartbeat_encode(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4,
                                        px4.BASE_MODE_ARMED if m.armed else px4.BASE_MODE_DISARMED,
                                        px4.custom_mode(px4.PX4_NAME[m.mode]), m.system_status)
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_STABILIZE_ENABLED
            if m.armed:
                base |= M.MAV_MODE_FLAG_SAFETY_ARMED
            if m.mode in ("AUTO", "GUIDED", "RTL", "LAND"):
                base |= M.MAV_MODE_FLAG_GUIDED_ENABLED | M.MAV_MODE_FLAG_AUTO_ENABLED
            return mav.heartbeat_encode(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                        MODES[m.mode], m.system_status)
        if msg_id == M.MAVLINK_MSG_ID_SYS_STATUS:
            sensors = (M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                       | M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | M.MAV_SYS_STATUS_SENSOR_GPS
                       | M.MAV_SYS_STATUS_SENSOR_BATTERY)
            health = sensors if m.position_ok else sensors & ~M.MAV_SYS_STATUS_SENSOR_GPS
            return mav.sys_status_encode(sensors, sensors, health, 200, int(m.voltage * 1000),
                                         int(m.current_a * 100), int(m.remaining_pct), 0, 0, 0, 0, 0, 0)
        if msg_id == M.MAVLINK_MSG_ID_BATTERY_STATUS:
            cell = int(m.voltage / m.cfg.cells * 1000)
            cells = [cell] * m.cfg.cells + [65535] * (10 - m.cfg.cells)
            return mav.battery_status_encode(0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767,
                                             cells, int(m.current_a * 100), int(m.used_ah * 1000), -1,
                                             int(m.remaining_pct))
        if msg_id == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            if m.t < m.cfg.gps_delay_s:
                if self.px4:
                    return None
                # No EKF origin yet: ArduCopter 4.1 SITL already streams it, with lat/lon 0 (seen in CI).
                return mav.global_position_int_encode(self._boot_ms(), 0, 0, 0, int(m.alt * 1000), 0, 0, 0, 0)
            return mav.global_position_int_encode(
                self._boot_ms(), round(m.lat * 1e7), round(m.lon * 1e7),
                int((m.alt + m.home_alt_msl()) * 1000), int(m.alt * 1000), 0, 0, int(-m.vz * 100), 0)
        if msg_id == M.MAVLINK_MSG_ID_GPS_RAW_INT:
            fix = m.gps_fix_type
            return mav.gps_raw_int_encode(int(time.time() * 1e6), fix, round(m.lat * 1e7), round(m.lon * 1e7),
                                          int((m.alt + m.home_alt_msl()) * 1000), 90 if fix >= 3 else 9999,
                                          120 if fix >= 3 else 9999, int(m.ground_speed * 100), 0,
                                          12 if fix >= 3 else 3)
        if msg_id == M.MAVLINK_MSG_ID_HOME_POSITION:
            if m.home is None:
                return None
            lat, lon, alt = m.home
            return mav.home_position_encode(round(lat * 1e7), round(lon * 1e7), int(alt * 1000), 0, 0, 0,
                                            [1, 0, 0, 0], 0, 0, 0)
        if msg_id == M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            return mav.extended_sys_state_encode(M.MAV_VTOL_STATE_UNDEFINED, m.landed_state)
        if msg_id == M.MAVLINK_MSG_ID_MISSION_CURRENT and self.px4:
            state = (px4.MISSION_STATE_NO_MISSION if not m.mission else px4.MISSION_STATE_COMPLETE
                     if m.mission_complete else px4.MISSION_STATE_ACTIVE if m.mission_running
                     else px4.MISSION_STATE_NOT_STARTED)
            return mav.mission_current_encode(m.mission_seq, len(m.mission) or 65535, state,
                                              1 if m.mode == "AUTO" else 2)
        if msg_id == M.MAVLINK_MSG_ID_MISSION_CURRENT:
            return mav.mission_current_encode(m.mission_seq, len(m.mission))
        if msg_id == M.MAVLINK_MSG_ID_EKF_STATUS_REPORT:
            return mav.ekf_status_report_encode(EKF_GOOD if m.position_ok else EKF_NO_GPS, 0.1, 0.1, 0.1, 0.1, 0)
        if msg_id == M.MAVLINK_MSG_ID_ATTITUDE:
            return mav.attitude_encode(self._boot_ms(), 0, 0, 0, 0, 0, 0)
        if msg_id == M.MAVLINK_MSG_ID_VFR_HUD:
            return mav.vfr_hud_encode(m.ground_speed, m.ground_speed, 0, 50 if m.flying else 0,
                                      m.alt + m.home_alt_msl(), -m.vz if m.vz else 0.0)
        if msg_id in _FULL_ONLY:
            return _FULL_ONLY[msg_id](self, m, mav)
        if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                    | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)
            version = px4.FLIGHT_SW_VERSION if self.px4 else 0x04050000
            return mav.autopilot_version_encode(caps, version, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 1)
        return None

    def _streams(self, now: float) -> None:
        # ArduPilot SITL's rates are wall-clock; PX4's lockstep SITL keeps them in simulated time.
        scale = 1.0 / self.speedup if self.px4 and self.speedup > 0 else 1.0
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + 1.0 * scale
            self._send(self._message(M.MAVLINK_MSG_ID_HEARTBEAT))
        for msg_id, interval in self.intervals.items():
            if self.full_telemetry and msg_id in FULL_TELEMETRY_HZ:
                interval = min(interval, 1.0 / FULL_TELEMETRY_HZ[msg_id])
            if now >= self._due.get(msg_id, 0.0):
                self._due[msg_id] = now + interval * scale
                msg = self._message(msg_id)
                if msg is not None:
                    self._send(msg)

    def _set_interval(self, msg_id: int, interval_us: float) -> int:
        if msg_id not in (M.MAVLINK_MSG_ID_HEARTBEAT,) and self._message(msg_id) is None \
                and msg_id not in (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, M.MAVLINK_MSG_ID_HOME_POSITION):
            return int(M.MAV_RESULT_UNSUPPORTED)
        if interval_us < 0:
            self.intervals.pop(msg_id, None)
        elif interval_us == 0:
            self.intervals[msg_id] = 1.0 / DEFAULT_HZ.get(msg_id, 1.0)
        else:
            self.intervals[msg_id] = max(0.001, interval_us / 1e6)
        return int(M.MAV_RESULT_ACCEPTED)

    # -- commands ----------------------------------------------------------------
    def _command(self, cmd: int, p: list[float]) -> tuple[int, str | None]:
        m = self.model
        if cmd == M.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] == 1:
                return m.arm()
            return m.disarm(force=int(p[1]) == 21196)
        if cmd == M.MAV_CMD_DO_SET_MODE and self.px4:
            name = px4.mode_from_params(p[1], p[2])
            if name is None:
                return M.MAV_RESULT_TEMPORARILY_REJECTED, "Unsupported auto mode"
            if name in px4.NOT_AVAILABLE:
                return M.MAV_RESULT_TEMPORARILY_REJECTED, \
                    f"Switching to {px4.NOT_AVAILABLE[name]} is currently not available"
            return m.set_mode(px4.FLOWN_AS[name])
        if cmd == M.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return M.MAV_RESULT_UNSUPPORTED, None
            name = MODE_NAMES.get(int(p[1]))
            return m.set_mode(name) if name else (M.MAV_RESULT_UNSUPPORTED, None)
        if cmd == M.MAV_CMD_NAV_TAKEOFF:
            return m.takeoff(p[6])
        if cmd == M.MAV_CMD_MISSION_START:
            return m.start_mission(int(p[0]))
        if cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return m.set_mode("RTL")
        if cmd == M.MAV_CMD_NAV_LAND:
            return m.set_mode("LAND")
        if cmd == M.MAV_CMD_DO_SET_MISSION_CURRENT:
            return (M.MAV_RESULT_ACCEPTED if m.set_current(int(p[0])) else M.MAV_RESULT_DENIED), None
        if cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            return self._set_interval(int(p[0]), p[1]), None
        if cmd == M.MAV_CMD_REQUEST_MESSAGE:
            msg = self._message(int(p[0]))
            if msg is None:
                return M.MAV_RESULT_UNSUPPORTED if int(p[0]) not in (M.MAVLINK_MSG_ID_HOME_POSITION,) \
                    else M.MAV_RESULT_FAILED, None
            self._pending_once.append(msg)
            return M.MAV_RESULT_ACCEPTED, None
        if cmd == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._pending_once.append(self._message(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
            return M.MAV_RESULT_ACCEPTED, None
        return M.MAV_RESULT_UNSUPPORTED, None

    def _parameter(self, msg: Any) -> None:
        params = self.model.params
        names = list(params)
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            wanted = names
        else:
            name = msg.param_id
            if isinstance(name, bytes):
                name = name.decode("ascii", "replace")
            name = name.rstrip("\x00")
            if kind == "PARAM_REQUEST_READ" and msg.param_index >= 0:
                wanted = names[msg.param_index:msg.param_index + 1]
            else:
                wanted = [name] if name in params else []  # ArduPilot does not answer an unknown name
            if kind == "PARAM_SET" and wanted:
                params[name] = float(msg.param_value)
                self._event("param", param=name, value=params[name])
        for name in wanted:
            self._send(self.mav.param_value_encode(name.encode(), params[name], M.MAV_PARAM_TYPE_REAL32,
                                                   len(names), names.index(name)))

    def _ack(self, msg: Any, command: int, result: int) -> None:
        self._send(self.mav.command_ack_encode(command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def handle(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        target = getattr(msg, "target_system", 0)
        if target not in (0, SYSID):
            return
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            if kind == "COMMAND_LONG":
                p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7]
            else:
                p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z]
            self._pending_once = []
            odd = self._odd_acks.get(msg.command)
            if odd:
                self._event("odd_ack", command=msg.command, result=odd[0])
                self._ack(msg, msg.command, odd.pop(0))
                return
            result, text = self._command(msg.command, p)
            if self.px4 and msg.command == M.MAV_CMD_DO_SET_MODE:
                # PX4 acks DO_SET_MODE twice: ACCEPTED at once, then the real result.
                self._ack(msg, msg.command, M.MAV_RESULT_ACCEPTED)
            if text:  # ArduPilot's checks send their text while the command runs, before the ack
                self._text(text, M.MAV_SEVERITY_CRITICAL if text.startswith(("PreArm", "Arm", "Switching"))
                           else M.MAV_SEVERITY_INFO)
            self._ack(msg, msg.command, result)
            for extra in self._pending_once:
                self._send(extra)
        elif kind == "SETUP_SIGNING" and not self.px4:
            # As ArduPilot (GCS_Signing): keep the key and sign with it; all zeros turns signing off. No answer.
            key = bytes(msg.secret_key)
            if any(key):
                self.transport.sign_with(key)
            else:
                self.transport.unsign()
            self._event("signing", on=any(key))
        elif kind == "SET_MODE" and self.px4:
            px4_name = px4.mode_from_params((msg.custom_mode >> 16) & 0xFF, (msg.custom_mode >> 24) & 0xFF)
            flown = px4.FLOWN_AS.get(px4_name or "")
            result, text = self.model.set_mode(flown) if flown else (M.MAV_RESULT_TEMPORARILY_REJECTED, None)
            self._ack(msg, M.MAVLINK_MSG_ID_SET_MODE, result)
            if text:
                self._text(text)
        elif kind == "SET_MODE":
            name = MODE_NAMES.get(msg.custom_mode)
            result, text = self.model.set_mode(name) if name else (M.MAV_RESULT_UNSUPPORTED, None)
            self._ack(msg, M.MAVLINK_MSG_ID_SET_MODE, result)  # ArduPilot acks SET_MODE as command 11
            if text:
                self._text(text)
        elif kind in ("PARAM_SET", "PARAM_REQUEST_READ", "PARAM_REQUEST_LIST"):
            self._parameter(msg)
        elif kind == "REQUEST_DATA_STREAM":
            for msg_id in STREAM_GROUPS.get(msg.req_stream_id, ()):
                if msg.start_stop and msg.req_message_rate > 0:
                    self.intervals[msg_id] = 1.0 / msg.req_message_rate
                else:
                    self.intervals.pop(msg_id, None)
        elif kind.startswith("MISSION_"):
            if not self.model.booted:
                return  # ArduCopter ignores the mission protocol while it calibrates its barometer at boot
            self.server.handle(msg, self.mav, now)

    # -- vehicle events ----------------------------------------------------------
    def _vehicle_events(self) -> None:
        m = self.model
        if m.home is None and m.position_ok:
            m.home = (m.lat, m.lon, m.cfg.home_alt_msl)
        events, m.events = m.events, []
        for name, fields in events:
            self._event(name, **fields)
            if name == "item_reached" and self.px4:
                self._send(self.mav.mission_item_reached_encode(fields["seq"]))
                self._reached_repeats.append([fields["seq"], m.t + px4.REACHED_PERIOD_S, px4.REACHED_REPEATS - 1])
            elif name == "item_reached":
                self._send(self.mav.mission_item_reached_encode(fields["seq"]))
                self._text(f"Reached command #{fields['seq']}")
            elif self.px4 and name in ("mission_item", "battery_failsafe", "failsafe"):
                pass  # ArduPilot's texts
            elif self.px4 and name == "mission_complete":
                self._text("Mission finished, loitering" if m.mode != "RTL" else "Mission finished")
            elif self.px4 and name == "mode" and fields["mode"] == "RTL":
                self._text("Returning to launch")
            elif self.px4 and name == "disarmed":
                self._text("Disarmed by landing" if fields["reason"] == "landed" else "Disarmed by external command")
            elif self.px4 and name == "armed":
                pass  # "Armed by external command" went with the ack
            elif self.px4 and name == "landed":
                self._text("Landing detected")
            elif name == "mission_item":
                cmd = M.enums["MAV_CMD"].get(fields["command"])
                label = cmd.name.replace("MAV_CMD_NAV_", "").replace("MAV_CMD_", "") if cmd else str(fields["command"])
                self._text(f"Mission: {fields['seq']} {label.title()}")
            elif name == "battery_failsafe":
                self._text(f"Battery 1 is {fields['level']} {fields['voltage']:.2f}V used "
                           f"{fields['used_mah']:.0f} mAh", M.MAV_SEVERITY_WARNING)
                if fields["action"]:
                    self._text("Battery Failsafe", M.MAV_SEVERITY_WARNING)
            elif name == "failsafe":
                self._text("EKF variance", M.MAV_SEVERITY_CRITICAL)
                self._text("EKF Failsafe: changed to LAND Mode", M.MAV_SEVERITY_CRITICAL)
            elif name == "disarmed":
                self._text("Disarming motors")
            elif name == "armed":
                self._text("Arming motors")
        for repeat in self._reached_repeats:  # PX4 sends each ITEM_REACHED about 10 times, 1 s apart
            if m.t >= repeat[1]:
                self._send(self.mav.mission_item_reached_encode(int(repeat[0])))
                repeat[1] += px4.REACHED_PERIOD_S
                repeat[2] -= 1
        self._reached_repeats = [r for r in self._reached_repeats if r[2] > 0]
        if m.mission_seq != self._last_mission_current:
            self._last_mission_current = m.mission_seq
            if M.MAVLINK_MSG_ID_MISSION_CURRENT in self.intervals:
                self._send(self._message(M.MAVLINK_MSG_ID_MISSION_CURRENT))

    # -- loop --------------------------------------------------------------
    def step(self, wall_dt: float, timeout: float = 0.005) -> None:
        for msg in self.transport.receive(timeout):
            record = {"wall": time.monotonic(), "sim": round(self.model.t, 3), "dir": "in",
                      "type": msg.get_type(), "fields": _fields(msg)}
            if msg._dropped:
                record["dropped"] = True
            if self.mav.signing.secret_key is not None:
                record["signed"] = bool(getattr(msg, "_signed", False))
            self.trace.write(record)
            if not msg._dropped and msg.get_type() != "BAD_DATA":
                self.handle(msg, time.monotonic())
        self.model.step(wall_dt * self.speedup)
        self._apply_timed()
        self._vehicle_events()
        now = time.monotonic()
        self.server.tick(self.mav, now)
        self._streams(now)

    def run(self, duration_s: float | None = None) -> None:
        last = time.monotonic()
        end = None if duration_s is None else last + duration_s
        while not self._stop.is_set() and (end is None or time.monotonic() < end):
            now = time.monotonic()
            self.step(now - last)
            last = now
        if self.transport.garbage:
            self._event("garbage", noise_bursts=self.transport.noise_bursts, corrupted=self.transport.corrupted)
        self.trace.close()
        self.transport.close()

    def start(self) -> "SimAutopilot":
        self._thread = threading.Thread(target=self.run, name="sim-autopilot", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)


def _fields(msg: Any) -> dict[str, Any]:
    d: dict[str, Any] = msg.to_dict()
    d.pop("mavpackettype", None)
    for k, v in d.items():
        if isinstance(v, float) and not math.isfinite(v):
            d[k] = None
    return d


def _plausible_extras() -> dict[int, Any]:
    """The messages only ``--full-telemetry`` sends: plausible values, read by nobody but the load they make."""
    def boot_us(sim: SimAutopilot) -> int:
        return sim._boot_ms() * 1000

    return {
        M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: lambda sim, m, mav: mav.local_position_ned_encode(
            sim._boot_ms(), 0.0, 0.0, -m.alt, 0.0, 0.0, m.vz),
        M.MAVLINK_MSG_ID_RAW_IMU: lambda sim, m, mav: mav.raw_imu_encode(
            boot_us(sim), 0, 0, -1000, 0, 0, 0, 200, 50, 400, 0, 4500),
        M.MAVLINK_MSG_ID_SCALED_PRESSURE: lambda sim, m, mav: mav.scaled_pressure_encode(
            sim._boot_ms(), 1013.25 - m.alt * 0.12, 0.0, 2500, 0),
        M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: lambda sim, m, mav: mav.servo_output_raw_encode(
            boot_us(sim) & 0xFFFFFFFF, 0, *([1500 if m.armed else 1000] * 4), *([0] * 12)),
        M.MAVLINK_MSG_ID_RC_CHANNELS: lambda sim, m, mav: mav.rc_channels_encode(
            sim._boot_ms(), 8, *([1500] * 8), *([0] * 10), 255),
        M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: lambda sim, m, mav: mav.nav_controller_output_encode(
            0.0, 0.0, 0, 0, 0, 0.0, 0.0, 0.0),
        M.MAVLINK_MSG_ID_SYSTEM_TIME: lambda sim, m, mav: mav.system_time_encode(
            int(time.time() * 1e6), sim._boot_ms()),
        M.MAVLINK_MSG_ID_POWER_STATUS: lambda sim, m, mav: mav.power_status_encode(5000, 0, 0),
        M.MAVLINK_MSG_ID_VIBRATION: lambda sim, m, mav: mav.vibration_encode(boot_us(sim), 0.1, 0.1, 0.1, 0, 0, 0),
        M.MAVLINK_MSG_ID_AHRS: lambda sim, m, mav: mav.ahrs_encode(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        M.MAVLINK_MSG_ID_AHRS2: lambda sim, m, mav: mav.ahrs2_encode(
            0.0, 0.0, 0.0, m.alt + m.home_alt_msl(), round(m.lat * 1e7), round(m.lon * 1e7)),
    }


_FULL_ONLY = _plausible_extras()
