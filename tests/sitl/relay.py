"""A loopback TCP relay between the executive and SITL: a tap on what the executive sends, and a stall.

The executive connects to ``relay.url``; the relay connects to the autopilot.
Every message the executive sends is parsed (pymavlink) and kept with its
wall time, also while stalled, when its bytes go nowhere: so a test can
assert on what the executive *tried* to send. ``stall(seconds)`` drops
everything both ways, like a radio out of range.
"""

from __future__ import annotations

import socket
import threading
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink2


class Relay:
    def __init__(self, upstream_port: int):
        self._upstream_port = upstream_port
        self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1", 0))
        self._server.listen(1)
        self.port = self._server.getsockname()[1]
        self.url = f"tcp:127.0.0.1:{self.port}"
        self.sent: list[tuple[float, object, bool]] = []  # (wall time, message, dropped)
        self._stalled_until = 0.0
        self._parser = mavlink2.MAVLink(None)
        self._parser.robust_parsing = True
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._accept, daemon=True, name="sitl-relay")
        self._thread.start()

    def stall(self, seconds: float) -> None:
        self._stalled_until = time.monotonic() + seconds

    @property
    def stalled(self) -> bool:
        return time.monotonic() < self._stalled_until

    def messages(self, after: float = 0.0, kinds: tuple[str, ...] | None = None, delivered_only=False):
        with self._lock:
            return [m for t, m, dropped in self.sent if t >= after and (kinds is None or m.get_type() in kinds)
                    and not (delivered_only and dropped)]

    def _accept(self) -> None:
        self._server.settimeout(0.2)
        while not self._stop.is_set():
            try:
                client, _ = self._server.accept()
            except OSError:
                continue
            upstream = socket.create_connection(("127.0.0.1", self._upstream_port), timeout=5)
            for a, b, tap in ((client, upstream, True), (upstream, client, False)):
                threading.Thread(target=self._pump, args=(a, b, tap), daemon=True).start()

    def _pump(self, src, dst, tap: bool) -> None:
        src.settimeout(0.2)
        while not self._stop.is_set():
            try:
                data = src.recv(65536)
            except socket.timeout:
                continue
            except OSError:
                break
            if not data:
                break
            dropped = self.stalled
            if tap:
                now = time.monotonic()
                with self._lock:
                    for m in self._parser.parse_buffer(data) or ():
                        if m.get_type() != "BAD_DATA":
                            self.sent.append((now, m, dropped))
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

    def close(self) -> None:
        self._stop.set()
        self._server.close()
