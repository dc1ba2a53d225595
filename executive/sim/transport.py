"""Bytes in and out of the simulator: UDP on loopback, or a pseudo-terminal.

Parsing and packing are pymavlink's; faults that lose messages live here.
"""

from __future__ import annotations

import os
import random
import select
import socket
import termios
import time
import tty
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2


class Transport:
    """Common to both: pymavlink codec, loss and outage faults."""

    def __init__(self, system: int = 1, component: int = 1, seed: int | None = None):
        self.mav = mavlink2.MAVLink(None, srcSystem=system, srcComponent=component)
        self.mav.robust_parsing = True
        self.loss_in = 0.0
        self.loss_out = 0.0
        self.silent_until = 0.0  # wall clock (time.monotonic)
        self.rng = random.Random(seed)

    def silent(self) -> bool:
        return time.monotonic() < self.silent_until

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
        if not dropped:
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
            self.peers[peer] = time.monotonic()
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


class PtyTransport(Transport):
    """A pseudo-terminal pair: the client opens ``device`` as a serial port."""

    def __init__(self, **kw: Any) -> None:
        super().__init__(**kw)
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        attrs = termios.tcgetattr(self._slave)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(self._slave, termios.TCSANOW, attrs)
        os.set_blocking(self.master, False)
        self.device = os.ttyname(self._slave)

    @property
    def url(self) -> str:
        return self.device

    def _read(self, timeout: float) -> bytes:
        ready, _, _ = select.select([self.master], [], [], timeout)
        if not ready:
            return b""
        try:
            return os.read(self.master, 65536)
        except (BlockingIOError, OSError):
            return b""

    def _write(self, buf: bytes) -> None:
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
