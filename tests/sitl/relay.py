"""Loopback relays between the executive and SITL: a tap on what the executive sends, and a stall.

The executive connects to ``relay.url``; the relay talks to the autopilot.
Every message the executive sends is parsed (pymavlink) and kept with its
wall time, also while stalled, when its bytes go nowhere: so a test can
assert on what the executive *tried* to send. ``stall(seconds)`` drops
everything both ways, like a radio out of range. ``Relay`` is TCP (ArduCopter's
SERIAL ports), ``UdpRelay`` UDP (PX4's MAVLink links).
"""

from __future__ import annotations

import socket
import threading
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sitl.faults import TcpRelay


class _Tap:
    def __init__(self) -> None:
        self.sent: list[tuple[float, object, bool]] = []  # (wall time, message, dropped)
        self._stalled_until = 0.0
        self._parser = mavlink2.MAVLink(None)
        self._parser.robust_parsing = True
        self._stop = threading.Event()
        self._lock = threading.Lock()

    def stall(self, seconds: float) -> None:
        self._stalled_until = time.monotonic() + seconds

    @property
    def stalled(self) -> bool:
        return time.monotonic() < self._stalled_until

    def messages(self, after: float = 0.0, kinds: tuple[str, ...] | None = None, delivered_only=False):
        with self._lock:
            return [m for t, m, dropped in self.sent if t >= after and (kinds is None or m.get_type() in kinds)
                    and not (delivered_only and dropped)]

    def _record(self, data: bytes, dropped: bool) -> None:
        now = time.monotonic()
        with self._lock:
            for m in self._parser.parse_buffer(data) or ():
                if m.get_type() != "BAD_DATA":
                    self.sent.append((now, m, dropped))


class Relay(_Tap, TcpRelay):
    """TCP (the campaign's relay, less its faults): what the executive sends is tapped, a stall drops both ways."""

    def __init__(self, upstream_port: int):
        _Tap.__init__(self)
        TcpRelay.__init__(self, upstream_port)

    def _drops(self, data: bytes, from_autopilot: bool) -> bool:
        """Whether these bytes go nowhere: while stalled (a subclass may drop more)."""
        return self.stalled

    def _pump(self, src, dst, from_autopilot: bool) -> None:
        src.settimeout(0.2)
        while not self._stop.is_set():
            try:
                data = src.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                break
            if not data:
                break
            dropped = self._drops(data, from_autopilot)
            if not from_autopilot:
                self._record(data, dropped)
            if dropped:
                continue
            try:
                dst.sendall(data)
            except OSError:
                break
        for s in (src, dst):
            try:
                s.close()
            except OSError:
                pass


class UdpRelay(_Tap):
    """The executive sends to ``url`` (udpout); the relay forwards to the autopilot's UDP port and back."""

    def __init__(self, upstream_port: int):
        super().__init__()
        self._upstream = ("127.0.0.1", upstream_port)
        self._down = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._down.bind(("127.0.0.1", 0))
        self._up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._up.bind(("127.0.0.1", 0))
        self.port = self._down.getsockname()[1]
        self.url = f"udpout:127.0.0.1:{self.port}"
        self._client: tuple[str, int] | None = None
        for src, tap in ((self._down, True), (self._up, False)):
            threading.Thread(target=self._pump, args=(src, tap), daemon=True, name="sitl-udp-relay").start()

    def _pump(self, src: socket.socket, tap: bool) -> None:
        src.settimeout(0.2)
        while not self._stop.is_set():
            try:
                data, peer = src.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                break
            dropped = self.stalled
            if tap:
                self._client = peer
                self._record(data, dropped)
            if dropped:
                continue
            try:
                if tap:
                    self._up.sendto(data, self._upstream)
                elif self._client is not None:
                    self._down.sendto(data, self._client)
            except OSError:
                pass

    def close(self) -> None:
        self._stop.set()
        for s in (self._down, self._up):
            s.close()
