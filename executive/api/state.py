"""What the onboard API shows: the flight as of the last tick, kept by a runner view at almost no cost to the tick.

``update()`` runs in the tick loop, so it only keeps references (the snapshot is immutable) and the nodes'
statuses and feedback, and notes a leaf's new status (a stage event) and a new point of the track; the API's own
thread turns them into JSON when a client asks (``document()``), and ``diff()`` tells what changed since a document
it sent before. The flight log's events (commands, answers, transfers, PoIs, requests) are kept here too,
for the WebSocket stream.

The sections of the document are made from the blackboard's outputs in their JSON form (``sections()``), so that
a flight log, which holds that form, replays as the same document (executive.api.recording).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import threading
import time
from collections import deque
from typing import Any

import py_trees

from executive.mavlink.snapshot import Snapshot
from executive.mission.progress import file_numbers
from executive.schema.ports import Output
from executive.tree.flight_log import EVENT_LOGGERS, KIND_OF_LOGGER, EventHandler, jsonable, stage_text, tree_nodes

EVENTS_KEPT = 500
TRACK_KEPT = 4000  # points; beyond it every other one is dropped (the track keeps its shape, at half the detail)
TRACK_STEP_M = 2.0  # a new track point once the vehicle moved this far
# Parameters the live view draws (thresholds on the battery, the ceiling), from the mission's.
VIEW_PARAMETERS = ("battery_low_pct", "battery_critical_pct", "max_altitude_m", "max_distance_m", "altitude_m")


class FlightState:
    """A runner view (``Runner(views=[...])``) for the API: the last tick's tree, telemetry and outputs."""

    def __init__(self, mission_name: str = "", inputs: dict[str, Any] | None = None,
                 parameters: dict[str, Any] | None = None, fence: dict[str, Any] | None = None,
                 diagram: Any = None) -> None:
        self._lock = threading.Lock()
        self.mission_name = mission_name
        self.inputs = inputs or {}  # name -> Port: the tree's declared inputs
        # For the live view: the thresholds it draws, the fence (Geofence.as_json()) and the tree's drawing
        # (executive.review.render.Diagram), none of which change during a flight.
        self.parameters = {k: v for k, v in (parameters or {}).items() if k in VIEW_PARAMETERS}
        self.fence = fence
        self.diagram = diagram
        self.started = time.time()
        self.version = 0
        self._snapshot: Snapshot | None = None
        self._nodes: list[dict[str, Any]] = []
        self._tree: tuple[Any, list[py_trees.behaviour.Behaviour]] = (None, [])  # root, its nodes (shape fixed)
        self._statuses: tuple[tuple[str, str], ...] = ()
        self._raw: list[tuple[Any, str]] = []  # the nodes' (Status, feedback) at the last update()
        self._raw_values: tuple[tuple[str, str], ...] = ()
        self._outputs: dict[str, Any] = {}
        self._sections: dict[str, tuple[int, Any]] = {}  # section -> (version it changed at, its JSON)
        self.events: deque[dict[str, Any]] = deque(maxlen=EVENTS_KEPT)
        self.event_count = 0
        self.listeners: list[Any] = []  # callables (no arguments), called after a change, from the tick's thread
        self._handler = EventHandler(self)
        self.read_key: Any = None  # blackboard.read, for the inputs' values
        self.link_info: Any = None  # () -> {"signing": bool, "counts": {...}}: the link's signing, for the view
        self.track: list[list[float]] = []  # [seconds since the first tick, lat, lon]
        self._track_start: float | None = None
        self._json_cache: dict[str, tuple[Any, Any]] = {}  # output key -> (the object, its JSON)
        self._json_lock = threading.Lock()
        self._document: dict[str, Any] | None = None  # the last document() but its inputs and link
        self._made_of: tuple[Any, dict[str, Any]] = ((), {})  # the statuses and JSON outputs it was made of
        self._known_pois: dict[int, dict[str, Any]] = {}  # every PoI of every plan so far (sections())

    def attach_logs(self) -> None:
        for name in EVENT_LOGGERS:
            logging.getLogger(name).addHandler(self._handler)

    def detach_logs(self) -> None:
        for name in EVENT_LOGGERS:
            logging.getLogger(name).removeHandler(self._handler)

    # -- the tick's side -----------------------------------------------------
    def update(self, root: py_trees.behaviour.Behaviour, t: Snapshot, values: dict[str, Any]) -> bool:
        if self._tree[0] is not root:  # the tree's shape is fixed once loaded (as the recorder's)
            self._tree = (root, list(root.iterate()))
            self._raw = []
        raw = [(n.status, n.feedback_message) for n in self._tree[1]]
        if raw != self._raw:  # most ticks change no node: their statuses' values are not looked up again
            self._raw = raw
            self._raw_values = tuple((status.value, feedback) for status, feedback in raw)
        statuses = self._raw_values
        stages: list[str] = []
        with self._lock:
            changed = t is not self._snapshot or statuses != self._statuses or values != self._outputs
            if not self._nodes:
                self._nodes = tree_nodes(root)
            if changed:
                if statuses != self._statuses:
                    stages = self._stages(self._statuses, statuses)
                self._track_point(t)
                self._snapshot, self._statuses, self._outputs = t, statuses, dict(values)
                self.version += 1
        for text in stages:
            self._append({"time": round(time.time(), 3), "logger": "stage", "kind": "stage", "level": "INFO",
                          "message": text})
        if changed:
            for listener in list(self.listeners):
                listener()
        return changed

    def _stages(self, old: tuple[tuple[str, str], ...], new: tuple[tuple[str, str], ...]) -> list[str]:
        out = []
        for i, (status, feedback) in enumerate(new):
            if i < len(self._nodes) and (i >= len(old) or old[i][0] != status):
                text = stage_text(self._nodes[i], status, feedback)
                if text is not None:
                    out.append(text)
        return out

    def _track_point(self, t: Snapshot) -> None:
        if t.lat_deg is None or t.lon_deg is None or (t.lat_deg == 0 and t.lon_deg == 0):
            return
        if self._track_start is None:
            self._track_start = t.time
        if self.track:
            _, lat, lon = self.track[-1]
            dx = (t.lon_deg - lon) * 111_320 * math.cos(math.radians(lat))
            if math.hypot((t.lat_deg - lat) * 111_320, dx) < TRACK_STEP_M:
                return
        self.track.append([round(t.time - self._track_start, 2), t.lat_deg, t.lon_deg])
        if len(self.track) > TRACK_KEPT:
            self.track = self.track[::2]

    def event(self, record: logging.LogRecord) -> None:
        logger = record.name.removeprefix("bt_exec.")
        self._append({"time": round(record.created, 3), "logger": logger, "kind": KIND_OF_LOGGER.get(logger, "log"),
                      "level": record.levelname, "message": record.getMessage()})

    def _append(self, event: dict[str, Any]) -> None:
        with self._lock:
            self.event_count += 1
            self.events.append({"n": self.event_count, **event})
        for listener in list(self.listeners):
            listener()

    # -- the API's side ------------------------------------------------------
    def document(self) -> dict[str, Any]:
        """Everything, as JSON: telemetry, mission progress, emergency, tree, inputs (the state at ``version``).
        Made once a version: the sections that did not change are the very objects of the last one."""
        with self._lock:
            t, statuses, outputs, nodes = self._snapshot, self._statuses, dict(self._outputs), self._nodes
            version = self.version
        cached = self._document
        if cached is None or cached["version"] != version:
            # A version is most often a new snapshot alone: the tree and the sections are made again only from
            # statuses or outputs (their JSON form, each object's made once) that are not the last document's.
            made_of = self._made_of
            as_json = self._as_json(outputs)
            if cached is None or statuses is not made_of[0]:
                tree = [dict(node, status=status, feedback=feedback) for node, (status, feedback)
                        in zip(nodes, statuses)]
            else:
                tree = cached["tree"]
            if cached is None or as_json.keys() != made_of[1].keys() \
                    or any(v is not made_of[1][k] for k, v in as_json.items()):
                parts = sections(as_json, self._known_pois)
            else:
                parts = {k: cached[k] for k in ("progress", "emergency", "plan")}
            self._made_of = (statuses, as_json)
            made = {"version": version, "mission": self.mission_name,
                    "telemetry": _telemetry(t) if t is not None else None, **parts, "tree": tree}
            if cached is not None:  # unchanged sections: the last document's objects (diff() compares by identity)
                made = {k: cached[k] if k in cached and cached[k] == v else v for k, v in made.items()}
            self._document = cached = made
        return {**cached, "inputs": self._input_values(),
                "link": self.link_info() if self.link_info is not None else None}

    def _as_json(self, outputs: dict[str, Any]) -> dict[str, Any]:
        """The outputs in their JSON form (as the flight log holds them), each made once per object."""
        out = {}
        with self._json_lock:  # not the tick's lock: a big plan's JSON never holds up a tick
            for key, value in outputs.items():
                cached = self._json_cache.get(key)
                if cached is None or cached[0] is not value:
                    cached = (value, jsonable(value))
                    self._json_cache[key] = cached
                out[key] = cached[1]
        return out

    def view(self) -> dict[str, Any]:
        """What the live view draws that does not change in a flight: the tree's nodes, the fence, the
        thresholds."""
        with self._lock:
            nodes = list(self._nodes)
        return {"mission": self.mission_name, "nodes": nodes, "fence": self.fence, "parameters": self.parameters,
                "started": self.started}

    def track_after(self, t: float = -1.0) -> list[list[float]]:
        with self._lock:
            return [p for p in self.track if p[0] > t]

    def events_after(self, n: int) -> list[dict[str, Any]]:
        with self._lock:
            return [e for e in self.events if e["n"] > n]

    def _input_values(self) -> dict[str, Any]:
        out = {}
        for name, port in self.inputs.items():
            value = self.read_key(name) if self.read_key is not None else port.default
            out[name] = {"value": value, "type": port.type.__name__, "expected": port.expected(), "doc": port.doc}
        return out


def diff(now: dict[str, Any], since: dict[str, Any] | None) -> dict[str, Any]:
    """The top-level sections of ``now`` that differ from ``since``: whole, but ``tree`` (the nodes that
    changed, by index) and ``telemetry`` (the fields that changed). All of ``now`` for None."""
    if since is None:
        return now
    out = {k: v for k, v in now.items() if since.get(k) is not v and since.get(k) != v}
    if "tree" in out and since.get("tree") and len(since["tree"]) == len(now["tree"]):
        out["tree"] = {str(i): node for i, (node, old) in enumerate(zip(now["tree"], since["tree"]))
                       if node != old}
    old_t, new_t = since.get("telemetry"), now.get("telemetry")
    if "telemetry" in out and isinstance(old_t, dict) and isinstance(new_t, dict) and old_t.keys() == new_t.keys():
        out["telemetry"] = {k: v for k, v in new_t.items() if old_t[k] != v}
    return out


def sections(outputs: dict[str, Any], known: dict[int, dict[str, Any]] | None = None) -> dict[str, Any]:
    """The document's ``progress``, ``emergency`` and ``plan`` from the leaves' outputs by role (Output), in JSON
    form (live: jsonable() of the objects; replayed: as the flight log holds them). ``known`` keeps every PoI of
    every plan seen so far, by number: the plan's ``earlier`` lists those of earlier plans that this one no longer
    flies."""
    emergency = list(outputs.get("emergency") or ())
    plan = _plan(outputs.get(Output.MISSION_PLAN), outputs.get(Output.MISSION_CHANGES), outputs.get(Output.ROUTE))
    if plan is not None and known is not None:
        known.update({p["n"]: p for p in plan["pois"]})
        flying = {p["n"] for p in plan["pois"]}
        plan["earlier"] = [p for n, p in sorted(known.items()) if n not in flying]
    return {"progress": _progress(outputs),
            "emergency": {"fired": emergency, "in_charge": emergency[0] if emergency else None},
            "plan": plan}


def _telemetry(t: Snapshot) -> dict[str, Any]:
    """``jsonable(dataclasses.asdict(t))`` and ``on_ground``, less asdict's deep copy: every field is a plain
    value or a tuple of them (the coordinator's polls read one 4 times a second per vehicle)."""
    fields = t.__dict__
    out: dict[str, Any] = {name: jsonable(fields[name]) for name in _SNAPSHOT_FIELDS}
    out["on_ground"] = t.on_ground
    return out


_SNAPSHOT_FIELDS = tuple(f.name for f in dataclasses.fields(Snapshot))


def _progress(outputs: dict[str, Any]) -> dict[str, Any]:
    """PoIs reached, next and added, each by the number it keeps for the flight (as the summary numbers them),
    from MonitorMission's ``progress`` and ChangeMission's ``mission_changes``."""
    progress, plan = outputs.get(Output.PROGRESS), outputs.get(Output.MISSION_PLAN)
    changes = outputs.get(Output.MISSION_CHANGES)
    out: dict[str, Any] = {"pois_total": None, "pois_reached": None, "reached": [], "next": None, "order": [],
                           "added": [], "skipped": [], "changes": 0,
                           "current_seq": progress.get("current_seq") if progress else None,
                           "items": len(plan.get("items") or ()) if plan else None,
                           "transfer": list(outputs[Output.TRANSFER_PROGRESS]) if outputs.get(Output.TRANSFER_PROGRESS)
                           else None}
    if changes:
        ids = list(changes.get("ids") or ())
        reached = set(changes.get("done") or ()) | {ids[k - 1] for k in (progress or {}).get("reached", ())
                                                    if 0 < k <= len(ids)}
        left = [pid for pid in ids if pid not in reached]
        history = changes.get("history") or []
        out.update(pois_total=len(set(ids) | set(changes.get("done") or ())) + len(changes.get("skipped") or ()),
                   pois_reached=len(reached), reached=sorted(reached), next=left[0] if left else None,
                   order=ids, added=list(changes.get("added") or ()), skipped=list(changes.get("skipped") or ()),
                   refused=len(changes.get("refused") or ()), changes=len(history), history=history)
    elif progress:
        # Progress counts in flight order; PlanRoute's order numbers them as the file does (as the summary's
        # pois_done): a fleet's coordinator maps these numbers to its PoIs (seed 7, mission 10 of a fleet campaign
        # took a vehicle's first three in flight order for the file's first three).
        numbers = _in_file(outputs.get(Output.ROUTE), int(progress.get("pois_total") or 0))
        done = {numbers[k - 1] for k in progress.get("reached") or () if 0 < k <= len(numbers)}
        left = [n for n in numbers if n not in done]
        out.update(pois_total=progress.get("pois_total"), pois_reached=progress.get("pois_reached"),
                   reached=sorted(done), next=left[0] if left else None)
    return out


def _plan(plan: dict[str, Any] | None, changes: dict[str, Any] | None,
          route_plan: dict[str, Any] | None = None) -> dict[str, Any] | None:
    """The route to draw: every located item in flight order ([lat, lon]), and each PoI waypoint with the number
    it keeps for the flight."""
    if not plan:
        return None
    items = plan.get("items") or []
    flown = items[1:] if plan.get("home_slot") else items  # ArduPilot's seq 0 is home, not a place to fly to
    route = [[it["x"] / 1e7, it["y"] / 1e7] for it in flown if it.get("x") or it.get("y")]
    seqs = plan.get("poi_seqs") or ()
    ids = list((changes or {}).get("ids") or ()) or _in_file(route_plan, len(seqs))
    pois = []
    for k, seq in enumerate(seqs, start=1):
        if 0 <= seq < len(items):
            it = items[seq]
            pois.append({"n": ids[k - 1] if k <= len(ids) else k, "seq": seq, "lat": it["x"] / 1e7,
                         "lon": it["y"] / 1e7})
    return {"route": route, "pois": pois, "detours": list(plan.get("detour_seqs") or ())}


def _in_file(route: dict[str, Any] | None, total: int) -> list[int]:
    """The number in the file of each PoI in flight order, through PlanRoute's order (1..total where no route
    reordered them). A resumed flight's numbers in its original file are the summary's alone."""
    order = list((route or {}).get("order") or ())
    return file_numbers(total, order if len(order) == total else None)
