"""The simulated autopilot: commands, telemetry streams, faults, trace.

One loop, one thread: read what arrived, step the vehicle in simulated time
(wall time x speedup), answer, and send the streams that are due. Protocol
timeouts and telemetry rates are wall-clock; only flight and battery speed up.
On the stepped clock (executive.campaign.stepped) a flight's one thread calls
:meth:`SimAutopilot.step` instead, and the wall clock is the simulated one.
"""

from __future__ import annotations

import heapq
import struct
import threading
from dataclasses import replace
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.schema.clock import monotonic
from executive.sim.faults import Fault
from executive.sim.fence import FenceWatch
from executive.sim.mission_server import MissionServer
from executive.sim.personality import PERSONALITIES, ArduCopter
from executive.sim.second_station import SecondStation
from executive.sim.streams import DEFAULT_HZ, ENCODERS, FULL_TELEMETRY_HZ, STREAM_GROUPS
from executive.sim.trace import Trace, fields_of
from executive.sim.vehicle_model import Config, VehicleModel

M = mavlink2


class SimAutopilot:
    def __init__(self, transport: Any, config: Config | None = None, speedup: float = 1.0,
                 faults: list[Fault] | tuple[Fault, ...] = (), capacity: int | None = None, trace_path: Any = None,
                 params: dict[str, float] | None = None, autopilot: str = "ardupilot",
                 full_telemetry: bool = False) -> None:
        self.transport = transport
        self.mav = transport.mav
        self.personality: ArduCopter = PERSONALITIES[autopilot]()
        self.model = VehicleModel(config or Config(), personality=autopilot)
        self.model.params.update(params or {})
        self.speedup = speedup
        self.trace = Trace(trace_path)
        self.server = MissionServer(self.send, self.model, capacity or self.personality.mission_capacity,
                                    rng=transport.rng)
        self.fence = FenceWatch()
        self.intervals: dict[int, float] = {}  # msg id -> seconds (wall)
        self._due: dict[int, float] = {}
        self._next_heartbeat = 0.0
        self._timed = sorted((f for f in faults if f.at is not None and not f.after_arming),
                             key=lambda f: f.at or 0.0)
        self._after_arming = [f for f in faults if f.at is not None and f.after_arming]  # timed at the first arming
        # Simulated time starts at the ground station's first message (on UDP nothing can be sent before it):
        # boot, the GPS fix, the pre-arm checks and the timed faults then fall at the same points of a flight
        # however long its executive took to start.
        self.ground_heard = False
        self._heard_wall: float | None = None  # when it was heard: from then on the clock runs at speedup
        self._odd_acks: dict[int, list[int]] = {}  # MAV_CMD -> the results of its next answers (ack fault)
        self._late_p = 0.0
        self._late: list[tuple[float, int, Any]] = []  # (when, order, COMMAND_ACK) held back (late fault)
        self._acks_held = 0
        for f in faults:
            self._apply_static(f)
        self._boot_wall = monotonic()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last_mission_current: int | None = None
        self._pending_once: list[Any] = []
        self._text_id = 0
        self.full_telemetry = full_telemetry
        if full_telemetry:
            for msg_id, full_hz in FULL_TELEMETRY_HZ.items():
                self.intervals.setdefault(msg_id, 1.0 / full_hz)
        self.personality.configure(self)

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
        elif f.kind == "disorder":
            self.server.disorder_p = float(f.value)
        elif f.kind == "late":
            self._late_p = float(f.value)
        elif f.kind == "garbage":
            self.transport.garbage = float(f.value)
        elif f.kind == "nack":
            self.server.pending_nack.append(int(f.value))
        elif f.kind == "ack":
            command, result = f.value
            self._odd_acks.setdefault(command, []).append(result)

    def _apply_timed(self) -> None:
        if self._after_arming and self.model.armed:
            now = self.model.t
            self._timed = sorted([*self._timed, *(replace(f, at=now + (f.at or 0.0), after_arming=False)
                                                  for f in self._after_arming)], key=lambda f: f.at or 0.0)
            self._after_arming = []
        while self._timed and self.model.t >= (self._timed[0].at or 0.0):
            f = self._timed.pop(0)
            value: Any = f.value
            self._event("fault", kind=f.kind, value=f.value)
            if f.kind == "outage":
                self.transport.silent_until = monotonic() + value
            elif f.kind == "reboot":
                self._reboot(value)
            elif f.kind == "battery":
                self.personality.drain_battery_to(self.model, value)
            elif f.kind == "gps":
                self.model.lose_gps()
            elif f.kind == "push":
                self.model.push(*value)
            elif f.kind == "mission":
                result = SecondStation(self).replace_mission(value, monotonic())
                self._event("second_station_upload", waypoints=value, result=result)
            elif f.kind == "mode":
                result, _ = self.model.set_mode(self.personality.pilot_mode(value))  # the RC pilot's switch
                if result != M.MAV_RESULT_ACCEPTED:
                    self._event("fault_mode_refused", mode=value)

    def _reboot(self, silent_s: float) -> None:
        """As a power cycle: nothing heard or sent while it boots, then a fresh autopilot on the same storage."""
        self.transport.silent_until = monotonic() + silent_s
        self._boot_wall = monotonic()
        self.model.reboot()
        self.intervals.clear()
        self._due.clear()
        self._late.clear()
        self.server.abandon_upload()
        self._last_mission_current = None
        self.personality.configure(self)  # the streams it sends unasked (PX4's)

    # -- sending -----------------------------------------------------------
    def send(self, msg: Any) -> bool:
        dropped = self.transport.drops_next()
        if self.trace.on:
            record = {"wall": monotonic(), "sim": round(self.model.t, 3), "dir": "out", "type": msg.get_type(),
                      "fields": fields_of(msg)}
            if dropped:
                record["dropped"] = True
            self.trace.write(record)  # before the bytes leave: a test reading the trace sees it first
        self.transport.send(msg, dropped)
        return not dropped

    def _event(self, name: str, **fields: Any) -> None:
        self.trace.write({"wall": monotonic(), "sim": round(self.model.t, 3), "event": name, **fields})

    def text(self, text: str, severity: int = M.MAV_SEVERITY_INFO) -> None:
        parts = self.personality.text_chunks(text)
        if len(parts) == 1:
            self.send(self.mav.statustext_encode(severity, parts[0].encode()[:50]))
            return
        self._text_id = self._text_id % 65535 + 1  # the chunks of one text share an id (MAVLink 2 STATUSTEXT)
        for n, part in enumerate(parts):
            self.send(self.mav.statustext_encode(severity, part.encode(), self._text_id, n))

    def boot_ms(self) -> int:
        """Its time since boot (time_boot_ms): the machine's seconds until the ground station is heard, then the
        simulated ones, ``speedup`` a second, as SITL's own clock runs under its --speedup."""
        now = monotonic()
        if self.speedup == 1.0 or self._heard_wall is None:
            seconds = now - self._boot_wall
        else:
            since = max(self._boot_wall, self._heard_wall)
            seconds = (since - self._boot_wall) + (now - since) * self.speedup
        return int(seconds * 1000) & 0xFFFFFFFF

    # -- telemetry ---------------------------------------------------------
    def _message(self, msg_id: int) -> Any:
        encoder = ENCODERS.get(msg_id)
        return encoder(self, self.model, self.mav) if encoder else None

    def _streams(self, now: float) -> None:
        scale = self.personality.stream_scale(self.speedup)
        if now >= self._next_heartbeat:
            self._next_heartbeat = now + 1.0 * scale
            self.send(self._message(M.MAVLINK_MSG_ID_HEARTBEAT))
        for msg_id, interval in self.intervals.items():
            if self.full_telemetry and msg_id in FULL_TELEMETRY_HZ:
                interval = min(interval, 1.0 / FULL_TELEMETRY_HZ[msg_id])
            if now >= self._due.get(msg_id, 0.0):
                self._due[msg_id] = now + interval * scale
                msg = self._message(msg_id)
                if msg is not None:
                    self.send(msg)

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
        own = self.personality.command(m, cmd, p)
        if own is not None:
            return own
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
        if cmd in (M.MAV_CMD_DO_SET_SERVO, M.MAV_CMD_DO_GRIPPER):
            return self._payload(cmd, p)
        return M.MAV_RESULT_UNSUPPORTED, None

    def _payload(self, cmd: int, p: list[float]) -> tuple[int, str | None]:
        """DO_SET_SERVO on an output no motor uses (a quad's are 1-4), and DO_GRIPPER with GRIP_ENABLE 1, as
        ArduCopter answers them; a gripper not enabled is FAILED."""
        if cmd == M.MAV_CMD_DO_SET_SERVO:
            servo, pwm = int(p[0]), int(p[1])
            if not 5 <= servo <= 16 or not 800 <= pwm <= 2200:
                return M.MAV_RESULT_FAILED, None
            self._event("servo", servo=servo, pwm=pwm)
            return M.MAV_RESULT_ACCEPTED, None
        if not self.model.params.get("GRIP_ENABLE", 0):
            return M.MAV_RESULT_FAILED, None
        self._event("gripper", action="release" if int(p[1]) == 0 else "grab")
        return M.MAV_RESULT_ACCEPTED, None

    def _parameter(self, msg: Any) -> None:
        params = self.model.params
        names = list(params)
        kind = msg.get_type()
        types, bytewise = self.personality.param_types, self.personality.param_bytewise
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
                params[name] = param_number(msg.param_value, types.get(name, FLOAT_PARAM), bytewise)
                self._event("param", param=name, value=params[name])
        for name in wanted:
            kind_of = types.get(name, FLOAT_PARAM)
            self.send(self.mav.param_value_encode(name.encode(), param_wire(params[name], kind_of, bytewise),
                                                   kind_of, len(names), names.index(name)))

    def _ack(self, msg: Any, command: int, result: int) -> None:
        ack = self.mav.command_ack_encode(command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
        if self._late_p and self.transport.rng.random() < self._late_p:
            delay = self.transport.rng.uniform(0.3, 3.0)
            self._event("late_ack", command=command, result=result, delay_s=round(delay, 3))
            heapq.heappush(self._late, (monotonic() + delay, self._acks_held, ack))
            self._acks_held += 1
            return
        self.send(ack)

    def _send_late_acks(self, now: float) -> None:
        while self._late and self._late[0][0] <= now:
            self.send(heapq.heappop(self._late)[2])

    def handle(self, msg: Any, now: float) -> None:
        kind = msg.get_type()
        target = getattr(msg, "target_system", 0)
        if target not in (0, self.mav.srcSystem):  # its own system id is the transport's (--sysid)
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
            if self.personality.acks_at_once(msg.command):
                self._ack(msg, msg.command, M.MAV_RESULT_ACCEPTED)
            if text:  # ArduPilot's checks send their text while the command runs, before the ack
                self.text(text, M.MAV_SEVERITY_CRITICAL if text.startswith(("PreArm", "Arm", "Switching"))
                           else M.MAV_SEVERITY_INFO)
            self._ack(msg, msg.command, result)
            for extra in self._pending_once:
                self.send(extra)
        elif kind == "SETUP_SIGNING" and self.personality.signing:
            # As ArduPilot (GCS_Signing): keep the key and sign with it; all zeros turns signing off. No answer.
            key = bytes(msg.secret_key)
            if any(key):
                self.transport.sign_with(key)
            else:
                self.transport.unsign()
            self._event("signing", on=any(key))
        elif kind == "SET_MODE":
            result, text = self.personality.set_mode(self.model, msg.custom_mode)
            self._ack(msg, M.MAVLINK_MSG_ID_SET_MODE, result)
            if text:
                self.text(text)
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
            self.personality.on_event(self, name, fields)
            if name == "home_moved" and M.MAVLINK_MSG_ID_HOME_POSITION in self.intervals:
                self.send(self._message(M.MAVLINK_MSG_ID_HOME_POSITION))  # a home that has changed goes out at once
        self.personality.tick(self)
        if m.mission_seq != self._last_mission_current:
            self._last_mission_current = m.mission_seq
            if M.MAVLINK_MSG_ID_MISSION_CURRENT in self.intervals:
                self.send(self._message(M.MAVLINK_MSG_ID_MISSION_CURRENT))

    # -- loop --------------------------------------------------------------
    def step(self, wall_dt: float, timeout: float = 0.005) -> None:
        for msg in self.transport.receive(timeout):
            if self.trace.on:
                record = {"wall": monotonic(), "sim": round(self.model.t, 3), "dir": "in",
                          "type": msg.get_type(), "fields": fields_of(msg)}
                if msg._dropped:
                    record["dropped"] = True
                if self.mav.signing.secret_key is not None:
                    record["signed"] = bool(getattr(msg, "_signed", False))
                self.trace.write(record)
            if not msg._dropped and msg.get_type() != "BAD_DATA":
                if not self.ground_heard:
                    self.ground_heard = True
                    self._heard_wall = monotonic()
                    self._event("clock_started")
                self.handle(msg, monotonic())
        if self.ground_heard:
            self.model.step(wall_dt * self.speedup)
        self.fence.check(self)
        self._apply_timed()
        self._vehicle_events()
        now = monotonic()
        self._send_late_acks(now)
        self.server.tick(self.mav, now)
        self._streams(now)

    def run(self, duration_s: float | None = None) -> None:
        last = monotonic()
        end = None if duration_s is None else last + duration_s
        while not self._stop.is_set() and (end is None or monotonic() < end):
            now = monotonic()
            self.step(now - last)
            last = now
        if self.transport.garbage:
            self._event("garbage", noise_bursts=self.transport.noise_bursts, corrupted=self.transport.corrupted)
        self.trace.close()
        self.transport.close()

    def start(self) -> SimAutopilot:
        self._thread = threading.Thread(target=self.run, name="sim-autopilot", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)


FLOAT_PARAM = M.MAV_PARAM_TYPE_REAL32
_INT_PACK = {M.MAV_PARAM_TYPE_UINT8: "<B", M.MAV_PARAM_TYPE_INT8: "<b", M.MAV_PARAM_TYPE_UINT16: "<H",
             M.MAV_PARAM_TYPE_INT16: "<h", M.MAV_PARAM_TYPE_UINT32: "<I", M.MAV_PARAM_TYPE_INT32: "<i"}


def param_wire(value: float, param_type: int, bytewise: bool) -> float:
    """PARAM_VALUE.param_value: an integer cast to float (ArduPilot), or its bytes in the float's (PX4)."""
    fmt = _INT_PACK.get(param_type)
    if fmt is None:
        return value
    if not bytewise:
        return float(int(value))
    return float(struct.unpack("<f", struct.pack(fmt, int(value)).ljust(4, b"\0"))[0])


def param_number(wire: float, param_type: int, bytewise: bool) -> float:
    """PARAM_SET.param_value as the parameter's number (an integer parameter is truncated, as C does)."""
    fmt = _INT_PACK.get(param_type)
    if fmt is None:
        return float(wire)
    if not bytewise:
        return float(int(wire))
    return float(struct.unpack(fmt, struct.pack("<f", wire)[:struct.calcsize(fmt)])[0])
