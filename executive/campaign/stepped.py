"""A flight on the stepped clock: the executive and the simulator in one thread, on one simulated time.

Each step moves the clock on by ``STEP_S``, lets the simulated autopilot take what the executive sent, fly and
send what is due, then lets the link take what the autopilot sent (``MavlinkLink.pump``). The runner's waits
between ticks are made of such steps, so a tick woken by telemetry comes at the step its message arrived. The
two speak MAVLink through a loopback in memory (the simulator's MemoryTransport; the executive's pymavlink
connection reads it a chunk at a time, as ``udpout`` reads a datagram), each with its own pymavlink instance, as
they do in two processes over UDP, less the system calls; nothing random is left unseeded, so the same seed flies
the same flight, message for message.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from typing import Any

from executive.flight.mission_file import Mission
from executive.mavlink.mavutil_v2 import mavutil
from executive.schema.clock import MachineClock, SteppedClock, use, wall

STEP_S = 0.025  # 25 ms: four steps to a 10 Hz tick; the fastest stream asked for is 10 Hz (GLOBAL_POSITION_INT)


def sim_home_problem(mission: Mission, sim_home: str | None) -> str | None:
    """Why the simulator's home (``--sim-home``, else its own) cannot be the take-off point of ``mission``: inside
    an exclusion zone or outside an inclusion zone (said before the simulator starts), or None."""
    from executive.mission.limits import takeoff_problem
    from executive.sim.cli import parse_home
    from executive.sim.vehicle_model import Config
    lat, lon = parse_home(sim_home)[:2] if sim_home else (Config.home_lat, Config.home_lon)
    problem = takeoff_problem((lat, lon), mission.geofence)
    if problem is None:
        return None
    given = f"--sim-home {sim_home}" if sim_home else "the simulator's home; --sim-home LAT,LON,ALT sets another"
    return f"{mission.path}: {problem}: {given}"


class SteppedFlight:
    """The simulated autopilot ``bt-exec sim`` would start with ``sim_args`` (less ``--speedup``: simulated time
    is the only time), in this process, and the stepped clock as the process's clock until :meth:`close`."""

    def __init__(self, sim_args: list[str], limit_s: float | None = None) -> None:
        from executive.sim.cli import build, parser
        self.limit_s = limit_s  # simulated seconds after which on_limit is called, once
        self.on_limit: Callable[[str], None] | None = None
        self.clock = SteppedClock()
        self._machine: MachineClock | SteppedClock = use(self.clock)
        self._record_factory = logging.getLogRecordFactory()
        logging.setLogRecordFactory(self._stamped)
        try:
            self.sim = build(parser().parse_args(sim_args), memory=True)
        except BaseException:
            self.close()
            raise
        self.url = self.sim.transport.url
        self.link: Any = None
        self.steps = 0

    def _stamped(self, *args: Any, **kwargs: Any) -> logging.LogRecord:
        record = self._record_factory(*args, **kwargs)
        record.created = wall()
        record.msecs = (record.created % 1) * 1000
        return record

    def port(self, source_system: int, source_component: int) -> Any:
        """The executive's pymavlink connection to the simulator (MavlinkLink.open's ``port``)."""
        return _LoopbackPort(self.sim.transport, source_system, source_component)

    def attach(self, link: Any) -> None:
        """The executive's link, opened without its reader thread: each step pumps it."""
        self.link = link

    def step(self) -> None:
        self.clock.advance(STEP_S)
        self.sim.step(STEP_S, timeout=0.0)
        if self.link is not None:
            self.link.pump()
        self.steps += 1
        if self.limit_s is not None and self.clock.now >= self.limit_s and self.on_limit is not None:
            on_limit, self.on_limit = self.on_limit, None
            on_limit(f"the flight did not end within {self.limit_s:g} s of simulated time")

    def until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        """Step until ``done()`` or ``timeout_s`` simulated seconds have passed; whether it was done."""
        end = self.clock.now + timeout_s - 1e-9
        while not done():
            if self.clock.now >= end:
                return False
            self.step()
        return True

    def wait(self, event: threading.Event, timeout_s: float) -> bool:
        """The runner's wait between ticks: steps until ``event`` is set or the timeout has passed."""
        return self.until(event.is_set, timeout_s)

    def close(self) -> None:
        """The machine's clock back, the simulator's socket and trace closed (once)."""
        if getattr(self, "_closed", False):
            return
        self._closed = True
        sim = getattr(self, "sim", None)
        if sim is not None:
            sim.trace.close()
            sim.transport.close()
        use(self._machine)
        logging.setLogRecordFactory(self._record_factory)


class _LoopbackPort(mavutil.mavfile):  # type: ignore[misc]
    """pymavlink's connection over the simulator's MemoryTransport, read as ``udpout`` reads its socket: one
    chunk (one write of the simulator's) a read, parsed by pymavlink; what the executive writes is handed over."""

    def __init__(self, transport: Any, source_system: int, source_component: int) -> None:
        self._sim = transport
        super().__init__(None, transport.url, source_system=source_system, source_component=source_component,
                         input=False)

    def recv(self, n: int | None = None) -> bytes:
        return self._sim.outbox.popleft() if self._sim.outbox else b""

    def write(self, buf: bytes) -> None:
        self._sim.inbox.append(bytes(buf))

    def recv_msg(self) -> Any:  # as mavudp's: one chunk, at most one message
        if not self._sim.outbox and self.mav.buf_len() == 0:
            return None  # what parse_char(b"") of an empty buffer gives (robust parsing), at a step's cost
        self.pre_message()
        s = self.recv()
        if s and self.first_byte:
            self.auto_mavlink_version(s)
        m = self.mav.parse_char(s)
        if m is not None:
            self.post_message(m)
        return m

    def close(self) -> None:
        self._sim.outbox.clear()
