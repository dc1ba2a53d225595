"""What the onboard API shows: the flight as of the last tick, kept by a runner view at almost no cost to the tick.

``update()`` runs in the tick loop, so it only keeps references (the snapshot is immutable) and the nodes'
statuses and feedback; the API's own thread turns them into JSON when a client asks (``document()``), and
tells what changed since a version it sent before (``changes()``). The flight log's events (commands, answers,
transfers, PoIs, requests) are kept here too, for the WebSocket stream.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
from collections import deque
from typing import Any

import py_trees

from executive.mavlink.telemetry import Snapshot
from executive.tree.flight_log import EVENT_LOGGERS, EventHandler, jsonable, tree_nodes

EVENTS_KEPT = 500


class FlightState:
    """A runner view (``Runner(views=[...])``) for the API: the last tick's tree, telemetry and outputs."""

    def __init__(self, mission_name: str = "", inputs: dict[str, Any] | None = None) -> None:
        self._lock = threading.Lock()
        self.mission_name = mission_name
        self.inputs = inputs or {}  # name -> Port: the tree's declared inputs
        self.version = 0
        self._snapshot: Snapshot | None = None
        self._nodes: list[dict[str, Any]] = []
        self._statuses: tuple[tuple[str, str], ...] = ()
        self._outputs: dict[str, Any] = {}
        self._sections: dict[str, tuple[int, Any]] = {}  # section -> (version it changed at, its JSON)
        self.events: deque[dict[str, Any]] = deque(maxlen=EVENTS_KEPT)
        self.event_count = 0
        self.listeners: list[Any] = []  # callables (no arguments), called after a change, from the tick's thread
        self._handler = EventHandler(self)
        self.read_key: Any = None  # blackboard.read, for the inputs' values

    def attach_logs(self) -> None:
        for name in EVENT_LOGGERS:
            logging.getLogger(name).addHandler(self._handler)

    def detach_logs(self) -> None:
        for name in EVENT_LOGGERS:
            logging.getLogger(name).removeHandler(self._handler)

    # -- the tick's side -----------------------------------------------------
    def update(self, root: py_trees.behaviour.Behaviour, t: Snapshot, values: dict[str, Any]) -> bool:
        statuses = tuple((n.status.value, n.feedback_message) for n in root.iterate())
        with self._lock:
            changed = t is not self._snapshot or statuses != self._statuses or values != self._outputs
            if not self._nodes:
                self._nodes = tree_nodes(root)
            if changed:
                self._snapshot, self._statuses, self._outputs = t, statuses, dict(values)
                self.version += 1
        if changed:
            for listener in list(self.listeners):
                listener()
        return changed

    def event(self, record: logging.LogRecord) -> None:
        with self._lock:
            self.event_count += 1
            self.events.append({"n": self.event_count, "time": round(record.created, 3),
                                "logger": record.name.removeprefix("bt_exec."), "level": record.levelname,
                                "message": record.getMessage()})
        for listener in list(self.listeners):
            listener()

    # -- the API's side ------------------------------------------------------
    def document(self) -> dict[str, Any]:
        """Everything, as JSON: telemetry, mission progress, emergency, tree, inputs (the state at ``version``)."""
        with self._lock:
            t, statuses, outputs, nodes = self._snapshot, self._statuses, dict(self._outputs), self._nodes
            version = self.version
        tree = [dict(node, status=status, feedback=feedback) for node, (status, feedback) in zip(nodes, statuses)]
        emergency = list(outputs.get("emergency") or ())
        return {"version": version, "mission": self.mission_name,
                "telemetry": _telemetry(t) if t is not None else None,
                "progress": _progress(outputs), "emergency": {"fired": emergency, "in_charge": emergency[0]
                                                               if emergency else None},
                "tree": tree, "inputs": self._input_values()}

    def changes(self, since: dict[str, Any] | None) -> dict[str, Any]:
        """The top-level sections of ``document()`` that differ from ``since`` (all of them for None)."""
        now = self.document()
        if since is None:
            return now
        out = {k: v for k, v in now.items() if since.get(k) != v}
        if "tree" in out and since.get("tree") and len(since["tree"]) == len(now["tree"]):
            out["tree"] = {str(i): node for i, (node, old) in enumerate(zip(now["tree"], since["tree"]))
                           if node != old}  # only the nodes that changed, by index
        return out

    def events_after(self, n: int) -> list[dict[str, Any]]:
        with self._lock:
            return [e for e in self.events if e["n"] > n]

    def _input_values(self) -> dict[str, Any]:
        out = {}
        for name, port in self.inputs.items():
            value = self.read_key(name) if self.read_key is not None else port.default
            out[name] = {"value": value, "type": port.type.__name__, "expected": port.expected(), "doc": port.doc}
        return out


def _telemetry(t: Snapshot) -> dict[str, Any]:
    out: dict[str, Any] = jsonable(dataclasses.asdict(t))
    out["on_ground"] = t.on_ground
    return out


def _progress(outputs: dict[str, Any]) -> dict[str, Any]:
    """PoIs reached, next and added, each by the number it keeps for the flight (as the summary numbers them),
    from MonitorMission's ``progress`` and ChangeMission's ``mission_changes``."""
    progress, plan, changes = outputs.get("progress"), outputs.get("mission_plan"), outputs.get("mission_changes")
    out: dict[str, Any] = {"pois_total": None, "pois_reached": None, "reached": [], "next": None, "order": [],
                           "added": [], "skipped": [], "changes": 0,
                           "current_seq": progress.current_seq if progress is not None else None,
                           "items": len(plan.items) if plan is not None else None,
                           "transfer": list(outputs["transfer_progress"]) if outputs.get("transfer_progress")
                           else None}
    if changes is not None:
        reached = changes.reached(progress)
        left = [pid for pid in changes.ids if pid not in reached]
        out.update(pois_total=len(set(changes.ids) | set(changes.done)) + len(changes.skipped),
                   pois_reached=len(reached), reached=sorted(reached), next=left[0] if left else None,
                   order=list(changes.ids), added=list(changes.added), skipped=list(changes.skipped),
                   refused=len(changes.refused),
                   changes=len(changes.history), history=jsonable(changes.summary()["history"]))
    elif progress is not None:
        left = [n for n in range(1, progress.pois_total + 1) if n not in progress.reached]
        out.update(pois_total=progress.pois_total, pois_reached=progress.pois_reached,
                   reached=list(progress.reached), next=left[0] if left else None)
    return out
