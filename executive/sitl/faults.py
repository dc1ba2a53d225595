"""Faults caused to a real ArduCopter from outside it, as the link or a person would cause them.

A relay on SERIAL0 (the executive's ``--connect tcp:…``) takes the link's faults (outages, loss, garbage); a ground
station on SERIAL1 takes the rest: a PARAM_SET that shrinks the pack (``BATT_CAPACITY``), one that kills the GPS
(``SIM_GPS_DISABLE``), a DO_SET_MODE as the pilot's switch would. Fault times are the autopilot's own
(``SYSTEM_TIME.time_boot_ms``): SITL's clock starts when the executive connects, as the simulator's does at its
first message. A SITL flight cannot repeat message for message (two processes on the machine's clock), but its
faults repeat: the same seed draws the same faults at the same points of the autopilot's time.

PX4's links are UDP: :class:`UdpFaultRelay` takes the same link faults between the executive and PX4's API link.
"""

from __future__ import annotations

import contextlib
import random
import socket
import threading
import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.mavlink.mavutil_v2 import mavutil
from executive.sim.faults import Fault
from executive.sitl.second_port import SecondPort

M = mavutil.mavlink


# -- the autopilot's time ----------------------------------------------------------------------------------------
class AutopilotTime:
    """SITL's own seconds since boot, from the last ``time_boot_ms`` heard, run on by the speed-up between."""

    def __init__(self, speedup: float) -> None:
        self.speedup = speedup
        self._heard: tuple[float, float] | None = None  # (autopilot seconds, wall monotonic)

    def heard(self, time_boot_ms: int) -> None:
        self._heard = (time_boot_ms / 1000.0, time.monotonic())

    def now(self) -> float | None:
        if self._heard is None:
            return None
        t, wall = self._heard
        return t + (time.monotonic() - wall) * self.speedup


# -- the link's faults ---------------------------------------------------------------------------------------------
class TcpRelay:
    """A TCP port on loopback (``url``) between the executive and an autopilot's TCP port: once the executive
    connects, one thread a direction calls ``_pump(src, dst, from_autopilot)``, which subclasses give."""

    def __init__(self, upstream_port: int) -> None:
        self._upstream_port = upstream_port
        self._stop = threading.Event()
        self._sockets: list[socket.socket] = []
        self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1", 0))
        self._server.listen(1)
        self.port = self._server.getsockname()[1]
        self.url = f"tcp:127.0.0.1:{self.port}"
        threading.Thread(target=self._accept, daemon=True, name="sitl-relay").start()

    def _accept(self) -> None:
        self._server.settimeout(0.2)
        while not self._stop.is_set():
            try:
                client, _ = self._server.accept()
            except OSError:
                continue
            upstream = socket.create_connection(("127.0.0.1", self._upstream_port), timeout=5)
            self._sockets += [client, upstream]
            for s in (client, upstream):  # before either pump starts: the first to end closes both
                s.settimeout(0.2)
            for src, dst, from_autopilot in ((client, upstream, False), (upstream, client, True)):
                threading.Thread(target=self._pump, args=(src, dst, from_autopilot), daemon=True,
                                 name="sitl-relay-pump").start()

    def _pump(self, src: socket.socket, dst: socket.socket, from_autopilot: bool) -> None:
        raise NotImplementedError

    def close(self) -> None:
        self._stop.set()
        for s in (self._server, *self._sockets):
            with contextlib.suppress(OSError):
                s.close()


class LinkFaults:
    """The link's faults, message by message (pymavlink frames each direction): outages drop both ways for their
    length of the executive's (wall) seconds from their autopilot time, ``loss`` drops each message with its
    chance both ways, ``garbage`` puts 1-40 random bytes before a message from the autopilot or flips one of its
    bits (its CRC then fails: lost), as a noisy serial line does. ``stall(seconds)`` drops both ways from now, as
    an outage does.

    With ``tap``, every message the executive sends is kept in ``sent`` with its wall time and whether it was
    dropped (``messages()``): what it tried to send, also while silent. A direction with nothing to do message by
    message (no fault on it, no tap) passes its bytes on as they come, but for a stall; ``counts`` count what
    was read. A subclass may drop more (``_drops``)."""

    def __init__(self, clock: AutopilotTime, faults: list[Fault], seed: int, tap: bool = False) -> None:
        self._clock = clock
        self._outages = sorted((f.at or 0.0, float(f.value)) for f in faults if f.kind == "outage")
        self._loss = max([float(f.value) for f in faults if f.kind == "loss"] or [0.0])
        self._garbage = max([float(f.value) for f in faults if f.kind == "garbage"] or [0.0])
        self._random = random.Random(seed)
        self._random_lock = threading.Lock()
        self._silent_until = 0.0
        self.counts = {"dropped": 0, "outage_dropped": 0, "noise_bursts": 0, "corrupted": 0}
        self.events: list[dict[str, Any]] = []
        self.tap = tap
        self.sent: list[tuple[float, Any, bool]] = []  # with tap: (wall time, message, dropped)
        self._sent_lock = threading.Lock()
        self._reads = {True: bool(self._outages or self._loss or self._garbage),  # keyed by from_autopilot
                       False: bool(self._outages or self._loss or tap)}

    def stall(self, seconds: float) -> None:
        """Drop everything both ways for ``seconds`` of wall time from now, like a radio out of range."""
        self._silent_until = max(self._silent_until, time.monotonic() + seconds)

    def messages(self, after: float = 0.0, kinds: tuple[str, ...] | None = None,
                 delivered_only: bool = False) -> list[Any]:
        """With ``tap``: the messages the executive sent from wall time ``after`` on (of ``kinds``; those that
        went on)."""
        with self._sent_lock:
            return [m for t, m, dropped in self.sent if t >= after and (kinds is None or m.get_type() in kinds)
                    and not (delivered_only and dropped)]

    def _drops(self, msg: Any, from_autopilot: bool) -> bool:
        """A subclass's own drops (a test's lossy moment), after the faults'."""
        return False

    def _heard(self, messages: list[Any], from_autopilot: bool) -> None:
        """Each direction's messages as read, before the faults (a relay that reads the autopilot's time)."""

    def _passed(self, parser: Any, data: bytes, from_autopilot: bool) -> bytes:
        """What goes on of ``data``, as it came from one side (``parser``: that side's pymavlink parser)."""
        if not self._reads[from_autopilot]:  # no outage is due (an outage makes both directions read): a stall
            return b"" if time.monotonic() < self._silent_until else data
        messages = parser.parse_buffer(data) or []
        self._heard(messages, from_autopilot)
        return bytes(self._faulted(messages, from_autopilot))

    def _silent(self) -> bool:
        now = time.monotonic()
        if now < self._silent_until:
            return True
        t = self._clock.now()
        while self._outages and t is not None and t >= self._outages[0][0]:
            _at, seconds = self._outages.pop(0)
            self._silent_until = now + seconds
            self.events.append({"autopilot_s": round(t, 2), "event": "outage", "seconds": seconds})
            return True
        return False

    def _chance(self) -> float:
        with self._random_lock:
            return self._random.random()

    def _dropped(self, msg: Any, from_autopilot: bool) -> bool:
        if self._silent():
            self.counts["outage_dropped"] += 1
            return True
        if self._loss and self._chance() < self._loss:
            self.counts["dropped"] += 1
            return True
        return self._drops(msg, from_autopilot)

    def _faulted(self, messages: Any, from_autopilot: bool) -> bytearray:
        """The bytes that go on of ``messages`` (pymavlink's, as parsed)."""
        out = bytearray()
        now = time.monotonic()
        for msg in messages or ():
            frame = bytes(msg.get_msgbuf())
            dropped = self._dropped(msg, from_autopilot)
            if self.tap and not from_autopilot and msg.get_type() != "BAD_DATA":
                with self._sent_lock:
                    self.sent.append((now, msg, dropped))
            if dropped:
                continue
            if from_autopilot and self._garbage and self._chance() < self._garbage:
                with self._random_lock:
                    if self._random.random() < 0.5:
                        out += bytes(self._random.randrange(256) for _ in range(self._random.randint(1, 40)))
                        self.counts["noise_bursts"] += 1
                    else:
                        bit = self._random.randrange(8 * len(frame))
                        flipped = bytearray(frame)
                        flipped[bit // 8] ^= 1 << (bit % 8)
                        frame = bytes(flipped)
                        self.counts["corrupted"] += 1
            out += frame
        return out


class FaultRelay(LinkFaults, TcpRelay):
    """TCP between the executive and ArduCopter's SERIAL0, with the link's faults (:class:`LinkFaults`)."""

    def __init__(self, upstream_port: int, clock: AutopilotTime, faults: list[Fault], seed: int,
                 tap: bool = False) -> None:
        LinkFaults.__init__(self, clock, faults, seed, tap)
        TcpRelay.__init__(self, upstream_port)  # last: its thread may hand a connection to _pump at once

    def _pump(self, src: socket.socket, dst: socket.socket, from_autopilot: bool) -> None:
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        while not self._stop.is_set():
            try:
                data = src.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                break
            if not data:
                break
            out = self._passed(parser, data, from_autopilot)
            if out:
                try:
                    dst.sendall(out)
                except OSError:
                    break
        for s in (src, dst):  # one side gone: the other sees it (a SERIAL port takes one client at a time)
            with contextlib.suppress(OSError):
                s.close()


class UdpFaultRelay(LinkFaults):
    """UDP between the executive and PX4's API link (its port 14580+N), with the link's faults
    (:class:`LinkFaults`). The executive connects ``udpout:`` to ``url``; the relay sends on to PX4 from a port of
    its own, and PX4 answers there (a PX4 link sends to the first sender heard on its port:
    ../shared/px4-sitl/README.md). Each datagram goes on as one datagram of what is left of it. The autopilot's
    ``time_boot_ms`` (SYSTEM_TIME, ATTITUDE, GLOBAL_POSITION_INT) sets ``clock``: PX4's lockstep time."""

    TIMED = ("SYSTEM_TIME", "ATTITUDE", "GLOBAL_POSITION_INT")

    def __init__(self, upstream_port: int, clock: AutopilotTime, faults: list[Fault], seed: int,
                 tap: bool = False) -> None:
        super().__init__(clock, faults, seed, tap)
        self._stop = threading.Event()
        self._upstream = ("127.0.0.1", upstream_port)
        self._down = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # the executive's side
        self._down.bind(("127.0.0.1", 0))
        self._up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # PX4's side
        self._up.bind(("127.0.0.1", 0))
        self.port = self._down.getsockname()[1]
        self.url = f"udpout:127.0.0.1:{self.port}"
        self._executive: tuple[str, int] | None = None
        for src, from_autopilot in ((self._down, False), (self._up, True)):
            threading.Thread(target=self._pump, args=(src, from_autopilot), daemon=True,
                             name="sitl-udp-fault-relay").start()

    def _pump(self, src: socket.socket, from_autopilot: bool) -> None:
        parser = mavlink2.MAVLink(None)
        parser.robust_parsing = True
        src.settimeout(0.2)
        while not self._stop.is_set():
            try:
                data, peer = src.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if not from_autopilot:
                self._executive = peer
            out = self._passed(parser, data, from_autopilot)
            try:
                if not out:
                    continue
                if not from_autopilot:
                    self._up.sendto(out, self._upstream)
                elif self._executive is not None:
                    self._down.sendto(out, self._executive)
            except OSError:
                continue

    def _heard(self, messages: list[Any], from_autopilot: bool) -> None:
        if from_autopilot:
            for msg in messages:
                if msg.get_type() in self.TIMED:
                    self._clock.heard(msg.time_boot_ms)

    def close(self) -> None:
        self._stop.set()
        for s in (self._down, self._up):
            with contextlib.suppress(OSError):
                s.close()


# -- the ground station's faults -------------------------------------------------------------------------------
class GroundStationFaults(SecondPort):
    """A ground station on SERIAL1 that causes the flight's timed faults at their autopilot time: ``battery:PCT``
    (BATT_CAPACITY shrunk so that what was used leaves PCT %: ArduPilot's remaining charge is the used mAh of
    the capacity), ``gps:lost`` (SIM_GPS_DISABLE 1: SITL's GPS stops), ``mode:NAME`` (DO_SET_MODE, as the pilot's
    switch does; SITL's own RC sits at minimum throttle, so a LOITER then comes down and lands). It reads the
    autopilot's time from SYSTEM_TIME, and keeps what it did for the flight's folder."""

    def __init__(self, url: str, clock: AutopilotTime, faults: list[Fault]) -> None:
        super().__init__(url, "sitl-ground-station")
        self._clock = clock
        self._timed = sorted((f for f in faults if f.kind in ("battery", "gps", "mode")), key=lambda f: f.at or 0.0)
        self._consumed_mah: float | None = None
        self._asked = False
        self.events: list[dict[str, Any]] = []
        self.start()

    def heard(self, conn: Any, msg: Any) -> None:
        kind = msg.get_type()
        if self.target is not None and not self._asked:
            self._asked = True
            for msg_id, hz in ((M.MAVLINK_MSG_ID_SYSTEM_TIME, 5.0), (M.MAVLINK_MSG_ID_BATTERY_STATUS, 2.0)):
                conn.mav.command_long_send(*self.target, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / hz,
                                           0, 0, 0, 0, 0)
        if kind == "SYSTEM_TIME":
            self._clock.heard(msg.time_boot_ms)
        elif kind == "BATTERY_STATUS":
            self._consumed_mah = float(msg.current_consumed)

    def after(self, conn: Any) -> None:
        t = self._clock.now()
        if self.target is not None and t is not None:
            while self._timed and t >= (self._timed[0].at or 0.0):
                self._cause(conn, self.target, self._timed.pop(0), t)

    def _cause(self, conn: Any, target: tuple[int, int], fault: Fault, t: float) -> None:
        event: dict[str, Any] = {"autopilot_s": round(t, 2), "event": fault.kind, "value": fault.value}
        if fault.kind == "battery":
            used = self._consumed_mah or 0.0
            # remaining % = 100 (1 - used / capacity); a pack of nothing used yet cannot be made to show less
            capacity = max(1.0, used / (1.0 - float(fault.value) / 100.0))
            conn.mav.param_set_send(*target, b"BATT_CAPACITY", capacity, M.MAV_PARAM_TYPE_REAL32)
            event.update(used_mah=round(used, 1), capacity_mah=round(capacity, 1))
        elif fault.kind == "gps":
            conn.mav.param_set_send(*target, b"SIM_GPS_DISABLE", 1, M.MAV_PARAM_TYPE_REAL32)
        elif fault.kind == "mode":
            custom = mavutil.mode_mapping_byname(M.MAV_TYPE_QUADROTOR).get(str(fault.value))
            if custom is None:
                event["problem"] = "no such ArduCopter mode"
            else:
                conn.mav.command_long_send(*target, M.MAV_CMD_DO_SET_MODE, 0, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                           custom, 0, 0, 0, 0, 0)
        self.events.append(event)
