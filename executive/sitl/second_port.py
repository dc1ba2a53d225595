"""A ground station of the harness's own on one of a SITL autopilot's other ports (ArduCopter's SERIAL1, SERIAL2),
beside the executive's link: it connects once the port takes a connection, says it is a GCS each second, and hands
each message of the autopilot's (component 1) to its subclass. The ground station that causes faults
(executive.sitl.faults) and the witness that records a fleet vehicle's own tlog (executive.sitl.witness) are two."""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from typing import Any

from executive.mavlink.mavutil_v2 import mavutil

M = mavutil.mavlink


class SecondPort:
    """A listener thread on ``url`` (``tcp:HOST:PORT``) as system ``source_system``; subclasses say what they do
    with each message (``heard``) and each second (``each_second``), and after each pass (``after``)."""

    source_system = 255
    recv_timeout_s = 0.1

    def __init__(self, url: str, name: str) -> None:
        self.url = url
        self.target: tuple[int, int] | None = None  # the autopilot, from its first HEARTBEAT
        self._stop = threading.Event()
        self._conn: Any = None
        self._thread = threading.Thread(target=self._run, daemon=True, name=name)

    def start(self) -> None:
        self._thread.start()

    def opened(self, conn: Any) -> None:
        """The connection is up (before the first message)."""

    def heard(self, conn: Any, msg: Any) -> None:
        """A message from the autopilot."""

    def each_second(self, conn: Any) -> None:
        """Beside the GCS HEARTBEAT, each second."""

    def after(self, conn: Any) -> None:
        """After each pass of the loop (a message heard or ``recv_timeout_s`` gone)."""

    def _connect(self) -> Any:
        # SITL binds its other serial ports once the first (SERIAL0) is connected: until then the port refuses.
        host, port = self.url.split(":")[1:]
        while not self._stop.is_set():
            try:  # a plain probe first: pymavlink's own retries print to stdout
                socket.create_connection((host, int(port)), timeout=1).close()
                return mavutil.mavlink_connection(self.url, source_system=self.source_system, source_component=190)
            except OSError:
                self._stop.wait(0.2)
        return None

    def _run(self) -> None:
        conn = self._conn = self._connect()
        if conn is None:
            return
        self.opened(conn)
        beat = 0.0
        try:
            while not self._stop.is_set():
                now = time.monotonic()
                if now >= beat:
                    beat = now + 1.0
                    with contextlib.suppress(OSError):
                        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                        self.each_second(conn)
                try:
                    msg = conn.recv_match(blocking=True, timeout=self.recv_timeout_s)
                except (OSError, ValueError):
                    msg = None
                if msg is not None and msg.get_srcComponent() == M.MAV_COMP_ID_AUTOPILOT1:
                    if self.target is None and msg.get_type() == "HEARTBEAT" \
                            and msg.autopilot != M.MAV_AUTOPILOT_INVALID:
                        self.target = (msg.get_srcSystem(), msg.get_srcComponent())
                    self.heard(conn, msg)
                self.after(conn)
        finally:
            with contextlib.suppress(OSError):
                conn.close()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        if self._conn is not None:  # its thread closes it; this one too if that thread is stuck
            with contextlib.suppress(OSError):
                self._conn.close()
