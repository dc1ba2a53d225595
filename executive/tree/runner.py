"""The tick loop: snapshot, tick, record what changed, until the tree is done or a stop is asked for; then what
on_stop commands a flying vehicle, and how the run ended.

Its parts: when to tick (executive.tree.ticks), what each tick changed (executive.tree.recorder, into the flight
log of executive.tree.flight_log), and the summary at the end (executive.tree.summary), each reading the leaves'
outputs by role (executive.tree.outputs).
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import py_trees

from executive.autopilots.modes import ModeRole
from executive.mavlink.snapshot import Snapshot
from executive.schema.clock import wall
from executive.schema.ports import Output, Port
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.flight_log import JsonLinesLog
from executive.tree.outcome import StopAction
from executive.tree.outputs import Outputs
from executive.tree.recorder import FlightRecorder, watch_log
from executive.tree.requests import RequestDesk, RequestInbox
from executive.tree.run_result import LinkTally, RunResult
from executive.tree.summary import SummaryBuilder, progress_held_late
from executive.tree.ticks import EARLY_TICK_BURST as EARLY_TICK_BURST  # the ration's figures, for their tests
from executive.tree.ticks import MIN_TICK_GAP_S as MIN_TICK_GAP_S
from executive.tree.ticks import TickScheduler, TickTiming
from executive.vehicle.interface import VehicleInterface

log = logging.getLogger("bt_exec.tree")

STOP_ACTION_S = 5.0  # how long on_stop rtl/land waits for the HEARTBEAT to show the mode


@dataclass(frozen=True)
class Aircraft:
    """What the tree flies: ``snapshot()`` the telemetry for the next tick, ``vehicle`` the leaves command, and
    ``close_link()``, called once the tree is done with the vehicle (before the result), the link's tally."""

    snapshot: Callable[[], Snapshot]
    vehicle: VehicleInterface
    close_link: Callable[[], LinkTally] | None = None


@dataclass(frozen=True)
class OnStop:
    """What a stop asked for (SIGINT/SIGTERM) does to a flying vehicle: ``continue`` commands nothing (the autopilot
    flies on with the uploaded mission); ``rtl``/``land``: ``leaf``, a mode leaf of the mission's registry, is ticked
    until the HEARTBEAT shows its mode (or STOP_ACTION_S)."""

    action: StopAction = StopAction.CONTINUE
    leaf: py_trees.behaviour.Behaviour | None = None


class Runner:
    """Ticks ``root`` against the blackboard until it ends or is stopped, flying ``aircraft`` for ``mission``.

    ``timing``: the tick rate and the clock the loop keeps (tests a simulated clock, flight the monotonic one);
    ``jsonl``: the flight log; ``inputs``: the tree's inputs the onboard API may set; ``views``: who sees each tick
    (``update(root, snapshot, outputs)``: the live view, the onboard API's state).
    """

    def __init__(self, root: py_trees.behaviour.Behaviour, mission: MissionContext, aircraft: Aircraft,
                 timing: TickTiming = TickTiming(), on_stop: OnStop = OnStop(), jsonl: JsonLinesLog | None = None,
                 inputs: Mapping[str, Port] | None = None, views: Sequence[Any] = ()) -> None:
        self.root = root
        self.tree = py_trees.trees.BehaviourTree(root)
        self._mission = mission
        self._aircraft = aircraft
        self._snapshot = aircraft.snapshot
        self.on_stop = on_stop
        self.schedule = TickScheduler(timing)
        self.wake = self.schedule.wake
        self.period = self.schedule.period
        self._clock = timing.clock
        self.outputs = Outputs(root)
        self.recorder = FlightRecorder(root, self.outputs, jsonl)
        self._summary = SummaryBuilder(root, mission, self.outputs)
        self._held: tuple[Any, Any] = (None, None)  # (progress, plan, changes, fired, reached), the progress held
        self._views = [v for v in views if v is not None]
        # The onboard API's requests (executive.tree.requests): answered, applied or handed to the tree per tick.
        self.inbox = RequestInbox()
        self.inbox.on_new = lambda: self.wake.set()
        self._desk = RequestDesk(self.inbox, root, inputs or {}, blackboard.write, blackboard.read)
        self._stop_reason: str | None = None
        self.serves_requests = False  # an onboard API hands it requests (set before run): leaves' setup is told
        self.ticks = 0
        self.tick_seconds: deque[float] = deque(maxlen=100_000)  # each tick's own duration (perf_counter)

    @property
    def tick_times(self) -> deque[float]:
        """When each of the last ticks ran (the runner's clock)."""
        return self.schedule.tick_times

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
        # The vehicle reaches the leaves through setup(**kwargs), as py_trees intends.
        # No setup() of ours blocks; a finite timeout would make py_trees install a signal handler.
        self.tree.setup(timeout=py_trees.common.Duration.INFINITE, vehicle=self._aircraft.vehicle,
                        serves_requests=self.serves_requests)

    def run(self) -> RunResult:
        start = self.schedule.start()
        self.prepare()
        self.recorder.header(self._mission)
        Status = py_trees.common.Status
        while True:
            now, early = self.schedule.until_due(lambda: self._stop_reason is not None)
            if self._stop_reason is not None:
                break
            snapshot, at = self._snapshot(), wall()  # what the tick saw, and when: its records' time
            if not self._tick(snapshot):
                break
            self.schedule.ticked(now, early)
            outputs = self._held_late(self.outputs.logged(), snapshot)
            changed = self.recorder.record(self.ticks, snapshot, now - start, at, outputs)
            self.recorder.watch(now, changed or self.ticks == 1)
            if self._views:
                for v in self._views:
                    v.update(self.root, snapshot, outputs)
            if self.root.status in (Status.SUCCESS, Status.FAILURE):
                break
        if self._stop_reason is not None:
            log.warning("stopping: %s", self._stop_reason)
            watch_log.info("the tree when stopped:\n%s", self.recorder.tree_text())
            self.root.stop(Status.INVALID)
            self.recorder.record(self.ticks, self._snapshot(), self._clock() - start)
            if not self._stop_reason.startswith("internal error"):
                self._act_on_stop(start)
        self._desk.close("the run has ended" + (f" ({self._stop_reason})" if self._stop_reason else ""))
        close_link = self._aircraft.close_link
        tally = close_link() if close_link is not None else None
        duration = self._clock() - start
        result = self._summary.result(self._snapshot(), duration, self.ticks, self.tick_seconds, self._stop_reason,
                                      self._desk.aborted, tally)
        self.recorder.close(self._clock() - start, self.ticks, result.summary())
        return result

    def _held_late(self, outputs: dict[str, Any], t: Snapshot) -> dict[str, Any]:
        """The outputs with the progress held to the reaches heard since MonitorMission last counted (as the
        summary will count them): what the flight log, the live view and the onboard API show. A fleet's
        coordinator reads its drop-out's count there; a reach at its emergency's tick was flown again."""
        progress = outputs.get(Output.PROGRESS)
        if progress is None:
            return outputs
        plan, changes, fired = (outputs.get(Output.MISSION_PLAN), outputs.get(Output.MISSION_CHANGES),
                                tuple(outputs.get("emergency") or ()))
        key = (progress, plan, changes, fired, t.mission_reached)
        made, held = self._held
        if made is None or any(a is not b for a, b in zip(made[:3], key[:3], strict=True)) or made[3:] != key[3:]:
            held = progress_held_late(plan, progress, changes, t.mission_reached, fired)
            self._held = (key, held)
        if held is not progress:
            outputs[Output.PROGRESS] = held
        return outputs

    def _tick(self, snapshot: Snapshot) -> bool:
        """One tick of the tree on ``snapshot``; False when a leaf raised (the run stops, the reason says so)."""
        blackboard.write("telemetry", snapshot)
        self._summary.saw(snapshot)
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
            return False
        self._desk.after_tick(self._tip())
        self.tick_seconds.append(time.perf_counter() - began)
        self.ticks += 1
        return True

    def _tip(self) -> str:
        tip = self.root.tip()
        return f"{tip.name}: {tip.feedback_message}" if tip is not None else "the tree is done"

    def _act_on_stop(self, start: float) -> None:
        """on_stop for a vehicle in the air, logged either way; the stop reason says what was done."""
        t = self._snapshot()
        if not t.armed or t.on_ground:
            return
        on_stop, vehicle = self.on_stop.action, self._aircraft.vehicle
        if on_stop is StopAction.CONTINUE or self.on_stop.leaf is None:
            log.warning("on_stop continue: the autopilot flies on as it is (%s, armed)", t.mode)
            self._stop_reason = f"{self._stop_reason}; on_stop continue: left flying in {t.mode}"
            return
        if not vehicle.in_control:
            log.warning("on_stop %s: not commanded, the executive is not in control", on_stop)
            self._stop_reason = f"{self._stop_reason}; on_stop {on_stop} not commanded (not in control)"
            return
        action = self.on_stop.leaf
        mode = vehicle.modes[ModeRole(on_stop.value)]
        log.warning("on_stop %s: switching to %s", on_stop, mode)
        action.setup(vehicle=vehicle)
        deadline = self._clock() + STOP_ACTION_S
        shown = False
        while self._clock() < deadline:
            t = self._snapshot()
            blackboard.write("telemetry", t)
            if t.mode == mode or t.on_ground:
                shown = True
                break
            action.tick_once()
            self.recorder.record(self.ticks, t, self._clock() - start)
            self.schedule.pause()
        action.stop(py_trees.common.Status.INVALID)
        outcome = f"{mode} shown" if shown else f"{mode} not shown after {STOP_ACTION_S:g} s"
        log.warning("on_stop %s: %s", on_stop, outcome)
        self._stop_reason = f"{self._stop_reason}; on_stop {on_stop}: {outcome}"
