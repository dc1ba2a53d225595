"""The flight recorder: what each tick changed, said to the operator (a stage started, done or FAILED) and written
to the flight log (executive.tree.flight_log), with the log's header and its closing summary; and the tree as it
stands when nothing has changed for a while."""

from __future__ import annotations

import logging
from typing import Any

import py_trees

from executive.mavlink.snapshot import Snapshot
from executive.schema.clock import wall
from executive.tree.blackboard import MissionContext
from executive.tree.flight_log import JsonLinesLog, tree_nodes
from executive.tree.outputs import Outputs

log = logging.getLogger("bt_exec.tree")
watch_log = logging.getLogger("bt_exec.watch")

# No node changing status or feedback this long (runner clock): the tree is logged, and again each period.
STALL_LOG_S = 60.0


def _operator_event(node: py_trees.behaviour.Behaviour, old: py_trees.common.Status | None,
                    new: py_trees.common.Status) -> bool:
    """At INFO a stage (a leaf) starting or ending; composites, halts and a quiet emergency check are -v detail."""
    Status = py_trees.common.Status
    if node.children or new == Status.INVALID:
        return False
    if getattr(node, "branch", None) is not None and new == Status.FAILURE:
        return False
    return new != old and not (old == Status.RUNNING and new == Status.RUNNING)


class FlightRecorder:
    """Records ``root``'s run: node statuses and feedback as they change (logged for the operator), and, with
    ``jsonl``, one flight-log line per tick that changed something (nodes, telemetry fields, outputs, events)."""

    def __init__(self, root: py_trees.behaviour.Behaviour, outputs: Outputs, jsonl: JsonLinesLog | None) -> None:
        self.root = root
        self._outputs = outputs
        self._jsonl = jsonl
        self._nodes = list(root.iterate())  # the tree's shape is fixed once loaded
        self._seen: list[list[Any]] = [[None, None] for _ in self._nodes]  # status, feedback as last logged
        self._statuses: list[Any] = []  # every node's status and feedback at the last record()
        self._messages: list[Any] = []
        self._last_snapshot: Snapshot | None = None
        self._last_keys: dict[str, Any] = {}
        self._last_change = 0.0
        self._next_stall_log = 0.0

    def header(self, mission: MissionContext) -> None:
        """The flight log's first line: the mission, its PoIs and fence, and every node of the tree."""
        if self._jsonl is None:
            return
        self._jsonl.write({"t": 0.0, "time": round(wall(), 3), "tick": 0, "header": {
            "mission": mission.name, "parameters": mission.parameters,
            "pois_source": mission.pois_source.describe(), "nodes": tree_nodes(self.root),
            "resumed_from": mission.resumed_from, "pois_done_before": list(mission.done_before),
            "pois_digest": mission.pois_digest,
            "poi_numbers": list(mission.poi_numbers) if mission.poi_numbers is not None else None,
            "fence": mission.geofence.as_json(), **self._jsonl.header}})

    def record(self, tick: int, snapshot: Snapshot, elapsed: float, at: float | None = None,
               outputs: dict[str, Any] | None = None) -> bool:
        """Log what changed at tick ``tick`` that began at ``at`` (wall); True when a node's status or feedback
        did. ``outputs``: the tick's Outputs.logged(), where the caller has it already."""
        changed_nodes: dict[str, str] = {}
        feedback: dict[str, str] = {}
        statuses = [node.status for node in self._nodes]
        messages = [node.feedback_message for node in self._nodes]
        if statuses != self._statuses or messages != self._messages:  # most ticks change no node
            self._statuses, self._messages = statuses, messages
            self._nodes_changed(changed_nodes, feedback)
        fields = snapshot.changed_fields(self._last_snapshot)
        self._last_snapshot = snapshot
        keys: dict[str, Any] = {}
        for name, value in (self._outputs.logged() if outputs is None else outputs).items():
            if value is not (last := self._last_keys.get(name)) and value != last:
                self._last_keys[name] = keys[name] = value
        events = self._jsonl.take_events() if self._jsonl is not None else []
        if self._jsonl is not None and (changed_nodes or feedback or fields or keys or events):
            record = {"t": round(elapsed, 3), "time": round(wall() if at is None else at, 3), "tick": tick,
                      "nodes": changed_nodes,
                      "feedback": feedback, "telemetry": fields}
            if keys:
                record["blackboard"] = keys
            if events:
                record["events"] = events
            self._jsonl.write(record)
        return bool(changed_nodes or feedback)

    def _nodes_changed(self, changed_nodes: dict[str, str], feedback: dict[str, str]) -> None:
        """The nodes whose status or feedback changed since last logged, into ``changed_nodes`` and ``feedback``,
        each said to the operator."""
        Status = py_trees.common.Status
        for node, seen in zip(self._nodes, self._seen):  # seen: [status, feedback] as last logged
            status = node.status
            if status is not seen[0]:
                old, seen[0] = seen[0], status
                if old is not None or status is not Status.INVALID:
                    changed_nodes[node.name] = status.value
                    why = f" ({node.feedback_message})" if node.feedback_message else ""
                    if _operator_event(node, old, status):
                        word = {Status.RUNNING: "started", Status.SUCCESS: "done"}.get(status, "FAILED")
                        log.log(logging.WARNING if status == Status.FAILURE else logging.INFO,
                                "%s %s%s", node.name, word, why)
                    else:
                        log.debug("%s: %s -> %s%s", node.name, old.value if old else "-", status.value, why)
            message = node.feedback_message
            if message and message != seen[1]:
                seen[1] = feedback[node.name] = message

    def watch(self, now: float, changed: bool) -> None:
        """After a tick at ``now``: the whole tree logged when nothing has ``changed`` for STALL_LOG_S."""
        if changed:
            self._last_change = now
            self._next_stall_log = now + STALL_LOG_S
        elif now >= self._next_stall_log:
            self._next_stall_log = now + STALL_LOG_S
            watch_log.warning("no change in the tree for %.0f s; the tree now:\n%s", now - self._last_change,
                              self.tree_text())

    def tree_text(self) -> str:
        return str(py_trees.display.unicode_tree(self.root, show_status=True)).rstrip()

    def close(self, elapsed: float, tick: int, summary: dict[str, Any]) -> None:
        """The flight log's last line, the run's summary (with the events since the last tick), and the log closed."""
        if self._jsonl is None:
            return
        record: dict[str, Any] = {"t": round(elapsed, 3), "time": round(wall(), 3), "tick": tick,
                                  "summary": summary}
        events = self._jsonl.take_events()
        if events:
            record["events"] = events
        self._jsonl.write(record)
        self._jsonl.close()
