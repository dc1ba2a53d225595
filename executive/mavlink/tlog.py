"""A standard MAVLink telemetry log (``.tlog``): every packet, both directions, as QGroundControl writes one.

Each record is the time (microseconds since the Unix epoch, 8 bytes big-endian)
followed by the packet's bytes as they went over the wire: what pymavlink's
``mavlogdump.py``, MAVExplorer, QGroundControl and Mission Planner read.
"""

from __future__ import annotations

import struct
import threading
from pathlib import Path
from typing import BinaryIO

from executive.schema.clock import wall


class TelemetryLog:
    def __init__(self, path: Path | str, durable: bool = True) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # Durable: unbuffered, each record one write(2), so a kill -9 loses nothing already written. Otherwise
        # buffered until close (the stepped clock's flight, where a kill loses the flight with its log anyway).
        self._file: BinaryIO | None = open(self.path, "xb", buffering=0 if durable else -1)  # noqa: SIM115 (close())
        self._lock = threading.Lock()
        self.packets = 0

    def write(self, packet: bytes, when: float | None = None) -> None:
        with self._lock:  # stamped under the lock: the reader's and the senders' records stay in time order
            if self._file is None or not packet:
                return
            usec = int((wall() if when is None else when) * 1e6)
            self._file.write(struct.pack(">Q", usec) + bytes(packet))
            self.packets += 1

    def close(self) -> None:
        with self._lock:
            if self._file is not None:
                self._file.close()
                self._file = None
