"""The coordinator's own log: one JSON line per allocation, decision and event (the vehicles' flight logs stay
their own)."""

from __future__ import annotations

import json
import logging
import threading
from pathlib import Path
from typing import Any

from executive.schema.clock import wall

log = logging.getLogger("bt_exec.fleet")


class FleetLog:
    """Appends ``{"time", "kind", "message", ...}`` lines to ``path`` and keeps them for the fleet's page."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._lock = threading.Lock()
        self._file = open(path, "a", buffering=1)  # noqa: SIM115 (open for the fleet's life)
        self.events: list[dict[str, Any]] = []

    def write(self, kind: str, message: str, **fields: Any) -> dict[str, Any]:
        event = {"time": round(wall(), 3), "kind": kind, "message": message, **fields}
        with self._lock:
            self._file.write(json.dumps(event, default=str) + "\n")
            self.events.append(event)
        level = logging.WARNING if kind in ("dropout", "uncovered", "refused") else logging.INFO
        log.log(level, "%s: %s", kind, message)
        return event

    def close(self) -> None:
        with self._lock:
            self._file.close()


def read_events(path: Path) -> list[dict[str, Any]]:
    """The lines of an earlier coordinator's log (``--attach``)."""
    out = []
    try:
        for line in path.read_text().splitlines():
            try:
                out.append(json.loads(line))
            except ValueError:
                continue  # the last line of a coordinator killed mid-write
    except OSError:
        pass
    return out
