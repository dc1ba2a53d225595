"""The tick loop: snapshot, tick, log what changed (executive.tree.flight_log), until the tree is done; then
how the run ended (executive.tree.outcome)."""

from __future__ import annotations

import logging
import threading
import time
from collections import deque
from typing import Any, Callable, Mapping, Sequence

import py_trees

from executive.mavlink.snapshot import Snapshot
from executive.schema.clock import monotonic, wall
from executive.schema.ports import Port
from executive.tree import blackboard
from executive.tree.blackboard import Emergency, MissionContext
from executive.tree.flight_log import LOGGED_KEYS, JsonLinesLog, output_keys, tree_nodes
from executive.tree.outcome import LinkTally, Outcome, RunResult, StopAction, landed_at, pois_accounted
from executive.tree.requests import RequestDesk, RequestInbox
from executive.vehicle.mavlink_vehicle import VehicleInterface

log = logging.getLogger("bt_exec.tree")

# Early ticks (a safety change, an answered command) are rationed: up to EARLY_TICK_BURST at once, then one per
# MIN_TICK_GAP_S, so a field that flaps cannot tick the tree flat out, while a change that comes right after
# another (the mode, then the charge below critical) is still served at once.
MIN_TICK_GAP_S = 0.01
EARLY_TICK_BURST = 3


class _EarlyTicks:
    """The ration of early ticks: a token bucket of EARLY_TICK_BURST, refilled one per MIN_TICK_GAP_S."""

    def __init__(self, now: float) -> None:
        self.tokens = float(EARLY_TICK_BURST)
        self._at = now

    def _refill(self, now: float) -> None:
        self.tokens = min(float(EARLY_TICK_BURST), self.tokens + (now - self._at) / MIN_TICK_GAP_S)
        self._at = now

    def wait_s(self, now: float) -> float:
        """How long until an early tick may run (0: now)."""
        self._refill(now)
        return 0.0 if self.tokens >= 1.0 - 1e-9 else (1.0 - self.tokens) * MIN_TICK_GAP_S

    def spend(self, now: float) -> None:
        self._refill(now)
        self.tokens = max(0.0, self.tokens - 1.0)


def _operator_event(node: py_trees.behaviour.Behaviour, old: py_trees.common.Status | None,
                    new: py_trees.common.Status) -> bool:
    """At INFO a stage (a leaf) starting or ending; composites, halts and a quiet emergency check are -v detail."""
    Status = py_trees.common.Status
    if node.children or new == Status.INVALID:
        return False
    if getattr(node, "branch", None) is not None and new == Status.FAILURE:
        return False
    return new != old and not (old == Status.RUNNING and new == Status.RUNNING)


STOP_ACTION_S = 5.0  # how long on_stop rtl/land waits for the HEARTBEAT to show the mode
# No node changing status or feedback this long (runner clock): the tree is logged, and again each period.
STALL_LOG_S = 60.0
watch_log = logging.getLogger("bt_exec.watch")


class Runner:
    """Ticks ``root`` against the blackboard until it ends or is stopped.

    ``snapshot`` returns the telemetry snapshot for the next tick; ``wake`` is
    set by the link when a safety-relevant field changes, to tick early.
    ``clock`` and ``wait`` (``wait(event, timeout) -> woken``) are the time the
    loop keeps; tests give a simulated clock, flight the monotonic one.
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, snapshot: Callable[[], Snapshot],
                 vehicle: VehicleInterface, mission: MissionContext, tick_hz: float = 10.0,
                 jsonl: JsonLinesLog | None = None, wake: threading.Event | None = None,
                 clock: Callable[[], float] = monotonic,
                 wait: Callable[[threading.Event, float], bool] | None = None,
                 view: Any = None, on_stop: StopAction = StopAction.CONTINUE,
                 stop_action: py_trees.behaviour.Behaviour | None = None,
                 close_link: Callable[[], LinkTally] | None = None, inbox: RequestInbox | None = None,
                 inputs: Mapping[str, Port] | None = None, views: Sequence[Any] = ()) -> None:
        self.root = root
        # What a stop asked for (SIGINT/SIGTERM) does to a flying vehicle: ``continue`` commands nothing (the
        # autopilot flies on with the uploaded mission); ``rtl``/``land``: ``stop_action``, a mode leaf of the
        # mission's registry, is ticked until the HEARTBEAT shows its mode (or STOP_ACTION_S).
        self.on_stop = on_stop
        self._stop_action = stop_action
        self._close_link = close_link  # called once the tree is done with the vehicle, before the result
        self._last_change = 0.0
        self._next_stall_log = 0.0
        # Who sees each tick: executive.review.watch.LiveView, the onboard API (executive.api) ...
        self._views = [v for v in (view, *views) if v is not None]
        self.tree = py_trees.trees.BehaviourTree(root)
        self._snapshot = snapshot
        self._vehicle = vehicle
        self._mission = mission
        self.period = 1.0 / tick_hz
        self._jsonl = jsonl
        self.wake = wake or threading.Event()
        # The onboard API's requests (executive.tree.requests): answered, applied or handed to the tree per tick.
        self.inbox = inbox or RequestInbox()
        self.inbox.on_new = lambda: self.wake.set()
        self._desk = RequestDesk(self.inbox, root, inputs or {}, blackboard.write, blackboard.read)
        self._clock = clock
        self._wait = wait or (lambda event, timeout: event.wait(timeout))
        self._stop_reason: str | None = None
        self._last_snapshot: Snapshot | None = None
        # Home as it was in the air: PX4, disarmed and landed, moves home to where it stands (after an RTL to a
        # rally point, HOME_POSITION is the rally point, maybe before a HEARTBEAT says disarmed), so where it
        # landed is measured from the flight's home.
        self._flight_home: tuple[float, float] | None = None
        self._last_keys: dict[str, Any] = {}
        self._outputs = output_keys(root)
        self.ticks = 0
        self.tick_times: deque[float] = deque(maxlen=1000)
        self.tick_seconds: deque[float] = deque(maxlen=100_000)  # each tick's own duration (perf_counter)

    def add_view(self, view: Any) -> None:
        """Another that sees each tick (``update(root, snapshot, outputs)``), e.g. the onboard API's state."""
        self._views.append(view)

    def request_stop(self, reason: str) -> None:
        self._stop_reason = reason
        self.wake.set()

    def prepare(self) -> None:
        blackboard.write("mission", self._mission)
        blackboard.write("emergency", ())
        blackboard.write("emergency_detail", {})
        blackboard.write("telemetry", self._snapshot())
        self._desk.prepare()
        self._nodes = list(self.root.iterate())  # the tree's shape is fixed once loaded
        self._seen: list[list[Any]] = [[None, None] for _ in self._nodes]  # _record's: status, feedback logged
        # The vehicle reaches the leaves through setup(**kwargs), as py_trees intends.
        # No setup() of ours blocks; a finite timeout would make py_trees install a signal handler.
        self.tree.setup(timeout=py_trees.common.Duration.INFINITE, vehicle=self._vehicle)

    def run(self) -> RunResult:
        start = self._clock()
        self.prepare()
        if self._jsonl is not None:
            self._jsonl.write({"t": 0.0, "time": round(wall(), 3), "tick": 0, "header": {
                "mission": self._mission.name, "parameters": self._mission.parameters,
                "pois_source": self._mission.pois_source.describe(), "nodes": tree_nodes(self.root),
                "resumed_from": self._mission.resumed_from, "pois_done_before": list(self._mission.done_before),
                "pois_digest": self._mission.pois_digest,
                "poi_numbers": list(self._mission.poi_numbers) if self._mission.poi_numbers is not None else None,
                "fence": self._mission.geofence.as_json(), **self._jsonl.header}})
        next_tick = start
        ration = _EarlyTicks(start)
        hold = threading.Event()  # never set: a plain wait
        Status = py_trees.common.Status
        while True:
            now = self._clock()
            if now < next_tick and self._stop_reason is None:
                self._wait(self.wake, max(0.0, next_tick - now))
                self.wake.clear()
                now = self._clock()
                while now < next_tick and self._stop_reason is None:  # woken early: within the ration?
                    wait_s = ration.wait_s(now)
                    if wait_s <= 0:
                        break
                    self._wait(hold, min(wait_s, next_tick - now))
                    now = self._clock()
            early = now < next_tick  # woken by a safety change or an answered command
            if self._stop_reason is not None:
                break
            snapshot, at = self._snapshot(), wall()  # what the tick saw, and when: its records' time
            blackboard.write("telemetry", snapshot)
            if snapshot.armed and not snapshot.on_ground and snapshot.home is not None:
                self._flight_home = snapshot.home
            began = time.perf_counter()
            self._desk.before_tick()
            try:
                if self.tree.visitors or self.tree.pre_tick_handlers or self.tree.post_tick_handlers:
                    self.tree.tick()
                else:  # BehaviourTree.tick less its walk of every node for visitors there are none of
                    self.root.tick_once()
            except Exception as exc:  # a bug in a leaf: stop the tree; the autopilot flies on as commanded
                log.exception("tick %d failed", self.ticks + 1)
                self._stop_reason = f"internal error in tick {self.ticks + 1}: {exc!r}"
                break
            self._desk.after_tick(self._tip())
            self.tick_seconds.append(time.perf_counter() - began)
            self.ticks += 1
            self.tick_times.append(now)
            if early:
                ration.spend(now)
            if self._record(snapshot, now - start, at) or self.ticks == 1:
                self._last_change = now
                self._next_stall_log = now + STALL_LOG_S
            elif now >= self._next_stall_log:
                self._next_stall_log = now + STALL_LOG_S
                watch_log.warning("no change in the tree for %.0f s; the tree now:\n%s", now - self._last_change,
                                  self._tree_text())
            if self._views:
                outputs = {k: self._output(k) for k in LOGGED_KEYS}
                for v in self._views:
                    v.update(self.root, snapshot, outputs)
            if self.root.status in (Status.SUCCESS, Status.FAILURE):
                break
            if not early:
                next_tick += self.period
                if next_tick < now:  # fell behind: do not try to catch up
                    next_tick = now + self.period
            next_tick = max(next_tick, now + MIN_TICK_GAP_S)
        if self._stop_reason is not None:
            log.warning("stopping: %s", self._stop_reason)
            watch_log.info("the tree when stopped:\n%s", self._tree_text())
            self.root.stop(Status.INVALID)
            self._record(self._snapshot(), self._clock() - start)
            if not self._stop_reason.startswith("internal error"):
                self._act_on_stop(start)
        self._desk.close("the run has ended" + (f" ({self._stop_reason})" if self._stop_reason else ""))
        tally = self._close_link() if self._close_link is not None else None
        result = self._result(self._clock() - start, tally)
        if self._jsonl is not None:
            record: dict[str, Any] = {"t": round(self._clock() - start, 3), "time": round(wall(), 3),
                                      "tick": self.ticks, "summary": result.summary()}
            events = self._jsonl.take_events()
            if events:
                record["events"] = events
            self._jsonl.write(record)
            self._jsonl.close()
        return result

    # -- logging -------------------------------------------------------------
    def _tip(self) -> str:
        tip = self.root.tip()
        return f"{tip.name}: {tip.feedback_message}" if tip is not None else "the tree is done"

    def _tree_text(self) -> str:
        return str(py_trees.display.unicode_tree(self.root, show_status=True)).rstrip()

    def _record(self, snapshot: Snapshot, elapsed: float, at: float | None = None) -> bool:
        """Log what changed at the tick that began at ``at`` (wall); True when a node's status or feedback did."""
        Status = py_trees.common.Status
        changed_nodes: dict[str, str] = {}
        feedback: dict[str, str] = {}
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
        fields = snapshot.changed_fields(self._last_snapshot)
        self._last_snapshot = snapshot
        keys: dict[str, Any] = {}
        for name in LOGGED_KEYS:
            value = self._output(name)
            if value is not (last := self._last_keys.get(name)) and value != last:
                self._last_keys[name] = keys[name] = value
        events = self._jsonl.take_events() if self._jsonl is not None else []
        if self._jsonl is not None and (changed_nodes or feedback or fields or keys or events):
            record = {"t": round(elapsed, 3), "time": round(wall() if at is None else at, 3), "tick": self.ticks,
                      "nodes": changed_nodes,
                      "feedback": feedback, "telemetry": fields}
            if keys:
                record["blackboard"] = keys
            if events:
                record["events"] = events
            self._jsonl.write(record)
        return bool(changed_nodes or feedback)

    def _act_on_stop(self, start: float) -> None:
        """on_stop for a vehicle in the air, logged either way; the stop reason says what was done."""
        t = self._snapshot()
        if not t.armed or t.on_ground:
            return
        if self.on_stop is StopAction.CONTINUE or self._stop_action is None:
            log.warning("on_stop continue: the autopilot flies on as it is (%s, armed)", t.mode)
            self._stop_reason = f"{self._stop_reason}; on_stop continue: left flying in {t.mode}"
            return
        if not self._vehicle.in_control:
            log.warning("on_stop %s: not commanded, the executive is not in control", self.on_stop)
            self._stop_reason = f"{self._stop_reason}; on_stop {self.on_stop} not commanded (not in control)"
            return
        action = self._stop_action
        mode = getattr(self._vehicle.modes, self.on_stop)
        log.warning("on_stop %s: switching to %s", self.on_stop, mode)
        action.setup(vehicle=self._vehicle)
        deadline = self._clock() + STOP_ACTION_S
        shown = False
        while self._clock() < deadline:
            t = self._snapshot()
            blackboard.write("telemetry", t)
            if t.mode == mode or t.on_ground:
                shown = True
                break
            action.tick_once()
            self._record(t, self._clock() - start)
            self._wait(self.wake, self.period)
            self.wake.clear()
        action.stop(py_trees.common.Status.INVALID)
        outcome = f"{mode} shown" if shown else f"{mode} not shown after {STOP_ACTION_S:g} s"
        log.warning("on_stop %s: %s", self.on_stop, outcome)
        self._stop_reason = f"{self._stop_reason}; on_stop {self.on_stop}: {outcome}"

    # -- outcome -----------------------------------------------------------
    def _tick_cost(self) -> dict[str, float] | None:
        if not self.tick_seconds:
            return None
        ms = sorted(t * 1000 for t in self.tick_seconds)
        return {"median": round(ms[len(ms) // 2], 3), "p99": round(ms[min(len(ms) - 1, int(len(ms) * 0.99))], 3),
                "max": round(ms[-1], 3)}

    def _result(self, duration: float, tally: LinkTally | None = None) -> RunResult:
        fired = list(blackboard.read("emergency") or ())
        detail = blackboard.read("emergency_detail") or {}
        plan = self._output("mission_plan")
        snapshot = self._snapshot()
        # MonitorMission's progress, not the last snapshot's: after landing
        # ArduPilot's MISSION_CURRENT goes back, and ITEM_REACHED lost in an outage never come.
        progress = self._output("progress")
        if plan is not None and progress is None:
            progress = plan.progress(snapshot.mission_reached, None)
        route = self._output("route")
        changes = self._output("mission_changes")
        # Not after the mission was replaced: the items reached since are another station's mission's.
        if plan is not None and progress is not None and not (changes is not None and changes.history) \
                and Emergency.MISSION_REPLACED.value not in fired:
            progress = plan.confirmed_late(progress, snapshot.mission_reached)
        pois = self._output("pois")
        if pois is None and self._mission.document is not None:  # stopped before the PoIs were read
            pois = self._mission.document.pois
        total, reached, unconfirmed, done = pois_accounted(progress, route, changes, self._mission, pois)
        upload = self._output("upload")
        common: dict[str, Any] = dict(pois_total=total, pois_reached=reached, pois_unconfirmed=unconfirmed,
                      pois_done=tuple(sorted(done)), resumed_from=self._mission.resumed_from, duration_s=duration,
                      ticks=self.ticks, route=self._route_summary(route),
                      upload_s=upload.seconds if upload else None, emergencies=fired,
                      upload_refusals=tuple(str(r) for r in upload.refusals) if upload else (),
                      link_outages=snapshot.link_outages, autopilot_reboots=snapshot.autopilot_reboots,
                      bad_frames=tally.bad_frames if tally is not None else snapshot.bad_frames,
                      signing=tally.signing if tally is not None else None, tick_ms=self._tick_cost(),
                      fence=self._fence_summary(),
                      landed_at=landed_at(snapshot, self._mission.geofence, self._flight_home),
                      changes=changes.summary() if changes is not None and (changes.history or changes.refused)
                      else None)
        Status = py_trees.common.Status
        if fired:
            # The branch in charge at the end: the one with the highest priority (tree order).
            branch = self._in_charge(fired)
            outcome = {Emergency.LINK_LOST.value: Outcome.NO_LINK,
                       Emergency.MISSION_REPLACED.value: Outcome.MISSION_REPLACED}.get(branch, Outcome.ABORTED)
            reason = f"{branch}: {detail.get(branch, '')}".strip()
            if self._stop_reason is not None:  # stopped while an emergency was in charge: both are said
                reason += f"; then {self._stop_reason}"
            return RunResult(outcome, reason, emergency=branch, **common)
        if self._stop_reason is not None:
            return RunResult(Outcome.ABORTED, self._stop_reason, **common)
        aborted = self._desk.aborted
        if aborted is not None:
            return RunResult(Outcome.ABORTED, f"aborted by request {aborted.id} ({aborted.action}) from "
                                              f"{aborted.source or '?'}", **common)
        if self.root.status == Status.SUCCESS:
            return RunResult(Outcome.COMPLETED, "mission completed", **common)
        tip = self.root.tip()
        reason = f"{tip.name}: {tip.feedback_message}" if tip is not None else "the tree failed"
        return RunResult(Outcome.ABORTED, reason, **common)

    def _route_summary(self, route: Any) -> dict[str, Any] | None:
        """The route's summary, its order numbered as the PoIs are in the file (a resumed flight flies some)."""
        if route is None:
            return None
        out: dict[str, Any] = route.summary()
        numbers = self._mission.poi_numbers
        if numbers is not None:
            out["order"] = [numbers[i] for i in route.order]
        return out

    def _fence_summary(self) -> dict[str, Any] | None:
        fence = self._mission.geofence
        uploaded, written = self._output("fence_upload"), self._output("fence_parameters")
        if not fence.defined and not fence.rally and uploaded is None:
            return None
        return {"autopilot_fence": str(self._mission.autopilot_fence), **fence.summary(),
                "uploaded": uploaded, "parameters_written": written}

    def _output(self, name: str) -> Any:
        """What the leaves wrote for default key ``name``: under the tree's remapped name, the latest stage in
        tree order that wrote one; the runner's own keys (and keys no leaf of this tree writes) as named."""
        for key in reversed(self._outputs.get(name, (name,))):
            value = blackboard.read(key)
            if value is not None:
                return value
        return None

    def _in_charge(self, fired: list[str]) -> str:
        order = [str(b) for b in (getattr(n, "branch", None) for n in self.root.iterate()) if b]
        ranked = [b for b in fired if b in order]
        if not ranked:
            return fired[-1]
        return min(ranked, key=order.index)
