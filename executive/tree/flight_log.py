"""The flight log: one JSON line per tick that changed something, after a header that describes the run.

The header lists every node (name, class, parent, leaf, emergency branch), so the tree at any tick can be
rebuilt from the log alone; each tick's record carries the node statuses and feedback that changed, the
telemetry fields that changed, the leaves' outputs that changed (executive.tree.outputs), and the events the
executive's loggers wrote since the last one. One logger interface serves stderr and the flight log alike.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import threading
from collections.abc import Callable
from typing import Any, TextIO

import py_trees

_PLAIN = frozenset((type(None), str, int, bool))
_ENCODER = json.JSONEncoder(default=str)  # json.dumps(..., default=str) builds one a call


def jsonable(value: Any) -> Any:
    kind = type(value)
    if kind in _PLAIN:
        return value
    if kind is float:  # the common cases first: a tick's record is mostly these
        return value if math.isfinite(value) else None
    if kind is dict:
        return {str(k): jsonable(v) for k, v in value.items()}
    if kind is tuple:
        return [jsonable(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return jsonable(dataclasses.asdict(value))
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    return value


# Loggers whose INFO-and-above records are events in the JSON-lines log: commands and their answers,
# transfers, emergencies, PoIs reached. One logger interface serves stderr and the flight log alike.
EVENT_LOGGERS = ("bt_exec.vehicle", "bt_exec.command", "bt_exec.mission", "bt_exec.emergency",
                 "bt_exec.behaviours", "bt_exec.link", "bt_exec.watch", "bt_exec.changes")


class JsonLinesLog:
    """One JSON object per tick that changed something, after a header describing the run.

    The header (``{"header": ...}``) lists every node (name, class, parent,
    leaf, emergency branch) so the tree at any tick can be rebuilt from the log
    alone; each tick's record carries the ``events`` logged since the last one.
    """

    def __init__(self, stream: TextIO, header: dict[str, Any] | None = None):
        self._stream = stream
        self.header = header or {}  # more for the header (the tree's drawing, for bt-exec view)
        self._events: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        self.handler = EventHandler(self)
        for name in EVENT_LOGGERS:
            logging.getLogger(name).addHandler(self.handler)

    def event(self, record: logging.LogRecord) -> None:
        with self._lock:
            self._events.append({"time": round(record.created, 3), "logger": record.name.removeprefix("bt_exec."),
                                 "level": record.levelname, "message": record.getMessage()})

    def take_events(self) -> list[dict[str, Any]]:
        with self._lock:
            events, self._events = self._events, []
        return events

    def write(self, record: dict[str, Any]) -> None:
        self._stream.write(_ENCODER.encode(jsonable(record)) + "\n")

    def close(self) -> None:
        for name in EVENT_LOGGERS:
            logging.getLogger(name).removeHandler(self.handler)
        self._stream.flush()
        self._stream.close()


class EventHandler(logging.Handler):
    """The events' loggers (EVENT_LOGGERS) at INFO and above, handed to ``to.event(record)``: the flight log's, and
    the onboard API's stream."""

    def __init__(self, to: Any) -> None:
        super().__init__(logging.INFO)
        self._to = to
        self._flight = flight_in_hand() if flight_in_hand is not None else None

    def emit(self, record: logging.LogRecord) -> None:
        if flight_in_hand is not None and flight_in_hand() is not self._flight:
            return  # another flight's record (a fleet flown in one process)
        self._to.event(record)


# A fleet flown in one process on the stepped clock (executive.campaign.stepped_fleet) runs its flights one at a
# time: this tells which flight runs now, so that each flight's handlers take only its own records (None: one flight).
flight_in_hand: Callable[[], object] | None = None


# What each event logger's records are in a timeline (the replay, the report, the live view).
KIND_OF_LOGGER = {"vehicle": "command", "command": "answer", "mission": "transfer", "emergency": "emergency",
                  "behaviours": "progress", "link": "link", "watch": "watch", "changes": "change"}
STATUS_WORD = {"RUNNING": "started", "SUCCESS": "done", "FAILURE": "failed"}


def stage_text(node: dict[str, Any], status: str, feedback: str | None) -> str | None:
    """A leaf's new status as a timeline line ("UploadMission done: 13 items verified"), or None: composites,
    INVALID, and an emergency condition that finds nothing wrong (FAILURE) are no stage event. ``node`` is one
    of tree_nodes()."""
    if not node.get("leaf") or status not in STATUS_WORD:
        return None
    branch = node.get("branch")
    if branch and status == "FAILURE":
        return None
    word = "fired" if branch and status == "SUCCESS" else STATUS_WORD[status]
    return f"{node['name']} {word}" + (f": {feedback}" if feedback else "")


def tree_nodes(root: py_trees.behaviour.Behaviour) -> list[dict[str, Any]]:
    """Every node of the built tree: name, class, parent, leaf or not, and its emergency branch."""
    out = []
    for node in root.iterate():
        branch = getattr(node, "branch", None)
        out.append({"name": node.name, "class": type(node).__name__,
                    "parent": node.parent.name if node.parent is not None else None,
                    "leaf": not node.children, "branch": str(branch) if branch is not None else None})
    return out
