"""A wire tap in its own process: forwards a client's MAVLink to an autopilot and back, and stamps the mission
protocol on the way, so request→item latency is seen on the wire, outside the client under test.

Bytes are forwarded first and parsed (pymavlink) after, so the tap adds one receive and one send each way. It
runs in a process of its own so that it never contends for the client's interpreter. ``Tap.latencies()`` gives,
for every MISSION_ITEM_INT the client sent since the last call, the seconds since the tap forwarded the
MISSION_REQUEST(_INT) for that seq; ``Tap.records()`` every message of the kinds it was asked to keep, with the
time it passed (``time.monotonic``) and its direction.
"""

from __future__ import annotations

import multiprocessing as mp
import select
import socket
import time
from typing import Any

MISSION = ("MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ITEM_INT", "MISSION_ITEM")


def _pairs(records: list[tuple[float, str, str, dict[str, Any]]]) -> list[float]:
    asked: dict[int, float] = {}
    out = []
    for t, direction, name, fields in records:
        if direction == "down" and name in ("MISSION_REQUEST", "MISSION_REQUEST_INT"):
            asked[fields["seq"]] = t
        elif direction == "up" and name in ("MISSION_ITEM_INT", "MISSION_ITEM") and fields["seq"] in asked:
            out.append(t - asked.pop(fields["seq"]))
    return out


def _serve(kind: str, upstream: tuple[str, int], pipe: Any, kept: tuple[str, ...]) -> None:
    from pymavlink.dialects.v20 import ardupilotmega as mavlink
    parsers = {"up": mavlink.MAVLink(None), "down": mavlink.MAVLink(None)}
    for p in parsers.values():
        p.robust_parsing = True
    records: list[tuple[float, str, str, dict[str, Any]]] = []
    if kind == "tcp":
        server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        pipe.send(server.getsockname()[1])
        client, _ = server.accept()
        up = socket.create_connection(upstream)
        for s in (client, up):
            s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        peer: Any = None
    else:
        client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        client.bind(("127.0.0.1", 0))
        up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        up.bind(("127.0.0.1", 0))
        pipe.send(client.getsockname()[1])
        peer = None
    while True:
        ready, _, _ = select.select([client, up, pipe], [], [], 1.0)
        for s in ready:
            if s is pipe:
                if pipe.recv() == "stop":
                    return
                pipe.send(records)
                records = []
                continue
            if kind == "tcp":
                try:
                    data = s.recv(65536)
                except OSError:  # the client or the autopilot went away
                    return
                if not data:
                    return
            else:
                data, addr = s.recvfrom(65536)
                if s is client:
                    peer = addr
            now = time.monotonic()
            if s is client:
                if kind == "tcp":
                    up.send(data)
                else:
                    up.sendto(data, upstream)
            elif kind == "tcp":
                client.send(data)
            elif peer is not None:
                client.sendto(data, peer)
            direction = "up" if s is client else "down"  # up: from the client to the autopilot
            for msg in parsers[direction].parse_buffer(data) or ():
                if msg.get_type() in kept:
                    records.append((now, direction, msg.get_type(), msg.to_dict()))


class Tap:
    """``Tap("tcp", ("127.0.0.1", 5760))``; connect the client to ``url``. ``kept``: the message kinds recorded."""

    def __init__(self, kind: str, upstream: tuple[str, int], kept: tuple[str, ...] = MISSION) -> None:
        ctx = mp.get_context("spawn")
        self._pipe, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(kind, upstream, child, kept), daemon=True)
        self._proc.start()
        if not self._pipe.poll(10):
            self.stop()
            raise RuntimeError("the tap did not start")
        port = self._pipe.recv()
        self.url = f"tcp:127.0.0.1:{port}" if kind == "tcp" else f"udpout:127.0.0.1:{port}"

    def records(self) -> list[tuple[float, str, str, dict[str, Any]]]:
        """(monotonic time, "up" or "down", type, fields) of each kept message since the last call."""
        self._pipe.send("records")
        if not self._pipe.poll(10):
            raise RuntimeError("the tap did not answer")
        return list(self._pipe.recv())

    def latencies(self) -> list[float]:
        return _pairs(self.records())

    def stop(self) -> None:
        if self._proc.is_alive():
            try:
                self._pipe.send("stop")
            except OSError:
                pass
            self._proc.join(3)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(3)
