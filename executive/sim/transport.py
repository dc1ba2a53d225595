"""Bytes in and out of the simulator: UDP on loopback, or a pseudo-terminal.

Parsing and packing are pymavlink's; faults that lose messages live here.
"""

from __future__ import annotations

import os
import random
import select
import socket
import termios
import tty
from collections import deque
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.schema.clock import monotonic, wall


class Transport:
    """Common to both: pymavlink codec, loss and outage faults."""

    def __init__(self, system: int = 1, component: int = 1, seed: int | None = None):
        self.mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)
        self.mav.robust_parsing = True
        self.loss_in = 0.0
        self.loss_out = 0.0
        self.silent_until = 0.0  # wall clock (time.monotonic)
        self.rng = random.Random(seed)
        self.garbage = 0.0  # the garbage fault's probability per message sent
        self.noise_bursts = 0
        self.corrupted = 0

    def sign_with(self, key: bytes) -> None:
        """MAVLink 2 signing with ``key``, as ArduPilot does once set up: sign everything sent, and take only
        what verifies (pymavlink's MAVLinkSigning); the rest arrives as BAD_DATA ("Invalid signature")."""
        s = self.mav.signing
        s.secret_key, s.sign_outgoing, s.link_id = key, True, 0
        s.allow_unsigned_callback = lambda mav, msg_id: False
        s.timestamp = int((max(wall(), 1420070400) - 1420070400) * 100_000)  # 10 µs units since 2015

    def unsign(self) -> None:
        s = self.mav.signing
        s.secret_key, s.sign_outgoing, s.allow_unsigned_callback = None, False, None

    def silent(self) -> bool:
        return monotonic() < self.silent_until

    def receive(self, timeout: float) -> list[Any]:
        """Messages that arrived within ``timeout``, after faults. Each has ``_dropped``."""
        data = self._read(timeout)
        if not data:
            return []
        out = []
        for msg in self.mav.parse_buffer(data) or []:
            msg._dropped = self.silent() or (self.loss_in and self.rng.random() < self.loss_in)
            out.append(msg)
        return out

    def drops_next(self) -> bool:
        """Whether a fault drops the next outgoing message (decided before it is traced)."""
        return self.silent() or bool(self.loss_out and self.rng.random() < self.loss_out)

    def send(self, msg: Any, dropped: bool = False) -> None:
        buf = msg.pack(self.mav)
        if dropped:
            return
        if self.garbage and self.rng.random() < self.garbage:
            if self.rng.random() < 0.5:  # line noise before the frame (it may hold a start byte)
                self.noise_bursts += 1
                self._write(bytes(self.rng.randrange(256) for _ in range(self.rng.randint(1, 40))))
            else:  # one bit flipped anywhere in the frame
                self.corrupted += 1
                frame = bytearray(buf)
                frame[self.rng.randrange(len(frame))] ^= 1 << self.rng.randrange(8)
                buf = bytes(frame)
        self._write(buf)

    def _read(self, timeout: float) -> bytes:
        raise NotImplementedError

    def _write(self, buf: bytes) -> None:
        raise NotImplementedError

    def close(self) -> None:
        pass


class UdpTransport(Transport):
    """``udpin:HOST:PORT``: bound here; replies go to every peer heard from."""

    def __init__(self, host: str, port: int, **kw: Any) -> None:
        super().__init__(**kw)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind((host, port))
        self.sock.setblocking(False)
        self.address = self.sock.getsockname()
        self.peers: dict[tuple[str, int], float] = {}

    @property
    def url(self) -> str:
        return f"udpin:{self.address[0]}:{self.address[1]}"

    def _read(self, timeout: float) -> bytes:
        ready, _, _ = select.select([self.sock], [], [], timeout)
        if not ready:
            return b""
        chunks = []
        while True:
            try:
                data, peer = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:
                continue
            self.peers[peer] = monotonic()
            chunks.append(data)
        return b"".join(chunks)

    def _write(self, buf: bytes) -> None:
        for peer in list(self.peers):
            try:
                self.sock.sendto(buf, peer)
            except OSError:
                self.peers.pop(peer, None)

    def close(self) -> None:
        self.sock.close()


class MemoryTransport(Transport):
    """The stepped clock's loopback, in this process: what the simulator writes waits in ``outbox`` as one chunk a
    write (one UDP datagram's worth), and what the other side writes is handed in through ``inbox``. As on UDP,
    nothing is sent before the other side has been heard from. Only bytes cross: each side parses its own."""

    url = "memory:"

    def __init__(self, **kw: Any) -> None:
        super().__init__(**kw)
        self.outbox: deque[bytes] = deque()
        self.inbox: deque[bytes] = deque()
        self.heard = False

    def _read(self, timeout: float) -> bytes:
        if not self.inbox:
            return b""
        self.heard = True
        data = b"".join(self.inbox)
        self.inbox.clear()
        return data

    def _write(self, buf: bytes) -> None:
        if self.heard:
            self.outbox.append(buf)


class PtyTransport(Transport):
    """A pseudo-terminal pair: the client opens ``device`` as a serial port.

    A pty moves bytes as fast as they are written. With ``baud``, each direction
    is paced as a UART at that rate would carry it (10 bits a byte: start, 8
    data, stop; full duplex): bytes the simulator sends reach the client no
    faster, and bytes the client sends are handed to the simulator only once
    they would have arrived.
    """

    PACE_S = 0.001  # outgoing bytes are released in slices this long

    def __init__(self, baud: int | None = None, **kw: Any) -> None:
        super().__init__(**kw)
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        attrs = termios.tcgetattr(self._slave)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(self._slave, termios.TCSANOW, attrs)
        os.set_blocking(self.master, False)
        self.device = os.ttyname(self._slave)
        self.byte_s = 10.0 / baud if baud else 0.0
        self._outbox = bytearray()
        self._tx_at = 0.0  # when the next outgoing byte starts on the line
        self._inbox: list[tuple[float, bytes]] = []  # (arrival time, bytes), in order
        self._rx_at = 0.0  # when the last incoming byte has arrived

    @property
    def url(self) -> str:
        return self.device

    def _read(self, timeout: float) -> bytes:
        if not self.byte_s:
            ready, _, _ = select.select([self.master], [], [], timeout)
            return self._drain() if ready else b""
        end = monotonic() + timeout
        while True:
            now = monotonic()
            self._pump(now)
            arrived = self._arrived(now)
            if arrived or now >= end:
                return arrived
            wake = end
            if self._outbox:
                wake = min(wake, now + self.PACE_S)
            if self._inbox:
                wake = min(wake, self._inbox[0][0])
            ready, _, _ = select.select([self.master], [], [], max(0.0, wake - now))
            if ready:
                data = self._drain()
                if data:
                    start = max(self._rx_at, monotonic())
                    self._rx_at = start + len(data) * self.byte_s
                    self._inbox.append((self._rx_at, data))

    def _drain(self) -> bytes:
        try:
            return os.read(self.master, 65536)
        except (BlockingIOError, OSError):
            return b""

    def _arrived(self, now: float) -> bytes:
        out = bytearray()
        while self._inbox and self._inbox[0][0] <= now:
            out += self._inbox.pop(0)[1]
        return bytes(out)

    def _pump(self, now: float) -> None:
        """Release the outgoing bytes the line has carried by ``now``."""
        if not self._outbox:
            return
        n = min(len(self._outbox), int((now - self._tx_at) / self.byte_s))
        if n > 0:
            self._put(bytes(self._outbox[:n]))
            del self._outbox[:n]
            self._tx_at += n * self.byte_s

    def _write(self, buf: bytes) -> None:
        if self.byte_s:
            if not self._outbox:  # an idle line starts now; it carries nothing ahead of time
                self._tx_at = max(self._tx_at, monotonic())
            self._outbox += buf
            self._pump(monotonic())
        else:
            self._put(buf)

    def _put(self, buf: bytes) -> None:
        try:
            os.write(self.master, buf)
        except (BlockingIOError, OSError):
            pass  # nobody reading: a serial line drops bytes too

    def close(self) -> None:
        for fd in (self.master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass
