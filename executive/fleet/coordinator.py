"""The coordinator: the fleet's work allocated, one executive per vehicle started and released together, then
watched through their onboard APIs: separation, drop-outs and their re-allocation, until every vehicle is down.

It never speaks to an autopilot: only to the executives' APIs (executive.api.client). Everything it decides goes
into its own log (``coordinator.jsonl``) and its state into ``coordinator.json`` in the run folder, so that a
coordinator started again on that folder (``--attach``) goes on from the vehicles' own state.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

from executive.api.client import ApiError
from executive.autopilots.registry import flavour_of
from executive.fleet import executives as ex_mod
from executive.fleet import leases, reallocations, run_folder, runtime, turns
from executive.fleet.allocation import VehicleStart, allocate
from executive.fleet.dropouts import Reallocation, dropout_reason, reallocate, start_of
from executive.fleet.executives import Executive
from executive.fleet.fleet_log import FleetLog
from executive.fleet.reallocations import Dropped
from executive.fleet.reckoning import route_left
from executive.fleet.separation import SeparationWatch
from executive.fleet.silent import SilentVehicles, its_own_again, possibly_twice, still_taken
from executive.fleet.silent_landings import SilentLandings, floor_pct
from executive.fleet.takeoffs import TakeOffs
from executive.fleet.turns import DONE
from executive.fleet.turns import ended as _ended
from executive.fleet.vehicles import (
    COMPLETED,
    DROPPED_OUT,
    FLYING,
    IDLE,
    PAUSED,
    READY,
    STARTING,
    UNREACHABLE,
    VehicleTrack,
)
from executive.fleet.way_home import heading_home as _heading_home
from executive.fleet.way_home import no_poi_left
from executive.mission.changes import flown_parameters
from executive.mission.pause_holds import FLEET
from executive.mission.route.estimate import RouteParameters
from executive.mission.types import Poi
from executive.schema.clock import monotonic, wall
from executive.tree.registry import LeafRole

log = logging.getLogger("bt_exec.fleet")

LOG_FILE = "coordinator.jsonl"
TICK_S = 0.2
READY_SLACK_S = 20.0  # beyond the mission's connect_timeout_s: the executives' own start-up, on a loaded machine
# A re-plan in flight searches this long at most (OR-Tools searches to its limit): a handful of PoIs over the
# survivors while they fly on, where a longer search costs the drop-out more time than it saves the makespan.
REPLAN_TIME_LIMIT_S = 0.3
# A survivor checks what it is sent at its own moment, after the plan and the send: the charge this much flight
# drains meanwhile is kept back (bench dropouts: real drop-outs accepted within 3 s, p99; a send may take 40 s at most).
REPLAN_MARGIN_S = 10.0
GONE_AFTER = 6  # lost_after_s: a dropped vehicle's silent API this long, and the coordinator ends without it
API_CLOSED_S = 3.0  # an API not ours silent this long after its vehicle headed home: its run has ended
# A vehicle dropped out by its own emergency flies its mission on until the autopilot takes the failsafe's mode
# (the DO_SET_MODE's round trip): it may reach the waypoint ahead meanwhile, and that PoI is not to be flown
# again. Its re-plan waits this long at most for its state to show it out of its mission's mode.
SETTLE_S = 2.0
STATE_FRESH_S = 1.0  # a state answered within this: still its vehicle's word (polls come 4 times a second)


class Coordinator:
    """One fleet's flight (``fleet``: executive.fleet.file.Fleet): allocated, launched, released, watched."""

    def __init__(self, fleet: Any, folder: Path, speedup: float = 1.0) -> None:
        self.fleet = fleet
        self.folder = folder
        self.speedup = speedup
        self.log = FleetLog(folder / LOG_FILE)
        self.pois: list[Poi] = []
        self.tracks: list[VehicleTrack] = []
        self.homes: dict[str, tuple[float, float]] = {}
        self.watch = SeparationWatch(fleet.horizontal_m, fleet.layer_m)
        self.silent = SilentVehicles(speedup)  # dropped out unheard: presumed to fly on (executive.fleet.silent)
        self.silent_landings = SilentLandings()  # who lands anyway beside a silent vehicle (its reserve reached)
        self.plan: dict[str, Any] = {}
        self.reallocations: list[Reallocation] = []
        self.earlier: list[dict[str, Any]] = []  # an earlier coordinator's re-allocations (--attach)
        self.uncovered: dict[int, str] = {}
        self.released_at: float | None = None  # wall()
        self.ended_at: float | None = None
        self._writes = runtime.jobs("fleet write")
        self._pending: set[str] = set()  # vehicles with a pause/resume in flight
        self.holderless: set[str] = set()  # executives from before pause holders (leases.pause)
        self._planner_lock = runtime.lock()
        self._save_lock = runtime.lock()
        self._replanning = 0
        self._queue_lock = runtime.lock()  # the re-plan queue: drop-outs not yet planned, and whether a job runs
        self._dropped: list[Dropped] = []
        self._replan_running = False
        # (start, end) of each wait of a re-plan's before asking a survivor again: a drop-out queued meanwhile
        # waited for the survivors too, not for the coordinator (its re-allocation's waited_s counts it).
        self._asking: list[tuple[float, float]] = []
        # Each vehicle's autopilot clock and charge when its mission (its ChangeMission) was first seen flying.
        self.mission_first: dict[str, tuple[float | None, float | None]] = {}
        self.takeoffs: TakeOffs | None = None  # take-offs in turn (executive.fleet.takeoffs), from the release
        self.leases = leases.Leases()  # its holds, each ending by itself unless renewed (executive.fleet.leases)

    # -- before take-off -------------------------------------------------------
    def allocate_work(self, pois: Sequence[Poi], homes: dict[str, tuple[float, float]]) -> Any:
        self.pois = list(pois)
        self.homes = homes
        starts = [VehicleStart.planned(v.name, homes[v.name], homes[v.name], v.route_parameters(),
                                       limits=v.limits()) for v in self.fleet.vehicles]
        areas: dict[str, list[tuple[float, float]]] = {}
        if self.fleet.work.survey is not None:  # one band of whole transects each (executive.fleet.area_split)
            from executive.fleet.area_split import split_survey
            grids, allocation, _, areas = split_survey(self.fleet.work.survey, starts, [])
            self.pois = grids
        else:
            allocation = allocate(starts, self.pois, objective=self.fleet.objective,
                                  time_limit_s=self.fleet.time_limit_s)
        self.plan = {"areas": areas,"routes": {k: list(r) for k, r in allocation.routes.items()},
                     "estimates_s": {k: round(s, 1) for k, s in allocation.estimates_s.items()},
                     "makespan_s": round(allocation.makespan_s, 1),
                     "single_vehicle_s": None if allocation.single_vehicle_s is None
                     else round(allocation.single_vehicle_s, 1),
                     "solve_s": round(allocation.solve_s, 3),
                     "uncovered": [list(u) for u in allocation.uncovered]}
        self.log.write("allocation", f"{len(self.pois)} PoIs over {len(starts)} vehicles: planned makespan "
                       f"{allocation.makespan_s:.0f} s (one vehicle alone {allocation.single_vehicle_s or 0:.0f} s)",
                       **self.plan)
        return allocation

    def launch(self, launcher: Callable[[Any, list[int]], Executive | None]) -> None:
        for v in self.fleet.vehicles:
            route = list(self.plan["routes"].get(v.name) or ())
            track = VehicleTrack(v.name, v.index, None, numbers=list(route), assigned=list(route))
            if not route and v.api is None:
                track.status, track.reason = IDLE, "nothing allocated to it"
            else:
                track.executive = launcher(v, route)
                if track.executive is not None and track.executive.started:
                    track.numbers = list(route)
                elif track.executive is not None:  # an executive already flying its own: its PoIs come later
                    track.numbers, track.assigned = [], []
            self.tracks.append(track)
        self.save()
        for t in self.tracks:
            t.start_polling()

    def wait_ready(self, timeout_s: float) -> list[VehicleTrack]:
        """Until every executive answers (it found its autopilot) or has ended; the unreachable ones."""
        end = monotonic() + timeout_s
        waiting = [t for t in self.tracks if t.status == STARTING]
        while waiting and monotonic() < end:
            for t in list(waiting):
                if t.first_ok is not None:
                    t.status = READY
                    waiting.remove(t)
                elif t.executive is not None and t.executive.alive() is False:
                    result = t.executive.summary() or {}
                    t.status, t.exit_code = UNREACHABLE, result.get("exit_code")
                    t.reason = result.get("reason") or "its executive ended before it answered"
                    waiting.remove(t)
            runtime.sleep(0.1)
        for t in waiting:
            t.status, t.reason = UNREACHABLE, f"its executive did not answer within {timeout_s:.0f} s"
        lost = [t for t in self.tracks if t.status == UNREACHABLE]
        for t in lost:
            self.log.write("unreachable", f"{t.name}: {t.reason}", vehicle=t.name)
        return lost

    def cancel(self) -> None:
        """Nothing flies: the executives started are ended on the ground."""
        for t in self.tracks:
            if t.executive is not None:
                ex_mod.stop(t.executive)
            t.stop_polling()
        self.log.write("cancelled", "not every vehicle could be reached: none was released, nothing flew")
        self.save()

    def release(self) -> None:
        # Ours, and any api: vehicle whose own tree waits on the same start input: released in turn (turns.gated).
        ours = [t for t in self.tracks if t.status == READY and t.executive is not None
                and (t.executive.started or turns.gated(t))]
        self.takeoffs = TakeOffs.of(self.fleet, self.homes)
        turns.join(self.takeoffs, self.tracks, monotonic())  # api: vehicles already taking off on their own
        go = self.takeoffs.start([t.name for t in ours], monotonic(), self.log.write)
        answers = list(self._writes.map(lambda t: (t, t.executive is not None and t.executive.release()),
                                        [t for t in ours if t.name in go]))
        self.released_at = wall()
        for t, ok in answers:
            self._released(t, ok)
            if ok and t.executive is not None and not t.executive.started:  # api: its PoIs once it flies
                self._submit(partial(self._give_route, t))
        for t in self.tracks:
            if t.status == READY and t.executive is not None and not t.executive.started and t not in ours:
                t.status = FLYING
                self._submit(partial(self._give_route, t))
        unleased = [n for n in self.takeoffs.waiting if not leases.takes_hold(self._track(n))]
        self.log.write("release", f"released {sum(ok for _, ok in answers)} of {len(ours)} vehicles"
                       + (f"; {', '.join(self.takeoffs.waiting)} to take off in turn" if self.takeoffs.waiting
                          else "")
                       + (f"; {', '.join(unleased)}: its tree declares no input {leases.HOLD_INPUT}, so if this "
                          f"coordinator dies before its turn it stays on the ground" if unleased else ""),
                       **({"unleased": unleased} if unleased else {}))
        self.save()

    def _released(self, t: VehicleTrack, ok: bool) -> None:
        t.status = FLYING if ok else t.status
        if not ok:
            t.reason = "it did not take the start"
            if self.takeoffs is not None:
                self.takeoffs.refused(t.name)

    def _take_offs(self) -> None:
        """Those waiting on the ground to take off in turn: released once clear (executive.fleet.takeoffs)."""
        for name in turns.take_offs(self.takeoffs, self.tracks, monotonic(), self.log.write):
            self._submit(partial(self._release_later, self._track(name)))

    def _release_later(self, t: VehicleTrack) -> None:
        self._released(t, ok := t.executive is not None and t.executive.release())
        if ok and t.executive is not None and not t.executive.started:  # api: its PoIs once it flies
            self._give_route(t)

    def _give_route(self, t: VehicleTrack) -> None:
        """An executive the coordinator did not start: its PoIs, added once its mission flies."""
        from executive.fleet.dropouts import send_pois
        route = list(self.plan["routes"].get(t.name) or ())
        end = monotonic() + 120
        while route and monotonic() < end and t.status != DROPPED_OUT:
            sent = send_pois(t, route, self.pois, self.fleet.work.survey)
            if sent.accepted:
                self.log.write("sent", f"{t.name} took its {len(route)} PoIs", vehicle=t.name, pois=route)
                return
            runtime.sleep(2.0)
        if t.status != DROPPED_OUT:  # (a drop-out plans its share over the others)
            for i in route:
                self.uncovered[i] = f"{t.name} did not take it"

    # -- in flight ---------------------------------------------------------------
    def fly(self) -> None:
        last_save = 0.0
        while True:
            now = monotonic()
            for t in self.tracks:
                self._update(t, now)
            self._separation()
            self._take_offs()
            leases.renew(self, now)
            if now - last_save > 1.0:
                if runtime.read_midway():
                    self.save()
                last_save = now  # the same moments whether saved or not (read_midway may change in flight)
            if all(t.status in DONE or (t.status == DROPPED_OUT and (t.exit_code is not None or self._gone(t, now)))
                   for t in self.tracks) and not self._replanning:
                break
            runtime.sleep(TICK_S)
        self.ended_at = wall()
        for t in self.tracks:
            t.stop_polling()
        self.save()

    def _update(self, t: VehicleTrack, now: float) -> None:
        if t.executive is None or t.status in DONE or (t.status == DROPPED_OUT and t.exit_code is not None):
            return
        state, _ = t.snapshot()
        if state is not None:
            t.reached |= t.reached_now(state)
        alive = t.executive.alive()
        if alive is False or (alive is None and self._down_after_flight(t)):
            result = t.executive.summary() or {}
            t.result = result
            t.exit_code = result.get("exit_code")
            done = set(result.get("pois_done") or ())
            t.reached |= {t.numbers[n - 1] for n in done if 0 < n <= len(t.numbers)}
            if t.status != DROPPED_OUT:
                if not t.left() and t.exit_code in (0, None):
                    t.status = COMPLETED
                    t.reason = result.get("reason") or (None if t.executive.started else
                                                        "its run ended on its way home, every PoI given reached")
                    if not t.executive.started:  # not ours: its run's exit code is what its last state showed
                        t.exit_code = 0
                    elif alive is False and t.exit_code is None:  # ours, dead without a summary (kill -9)
                        t.exit_code = -1
                        t.reason = "its executive died on its way home, every PoI given reached"
                    self.log.write("completed", f"{t.name}: {t.reason or 'landed'}", vehicle=t.name)
                else:
                    why = (f"its run ended ({result.get('result', '?')}: {result.get('reason', '?')})" if result
                           else "its executive ended without a summary (killed?)")
                    self._dropout(t, why, now)
            if t.status == DROPPED_OUT and t.exit_code is None:
                t.exit_code = -1 if alive is False else 0
            return
        if t.status == DROPPED_OUT:
            if self.silent.heard_again(t, now) and not t.emergency() and _mission_flying(t):
                self.silent.forget(t.name)
                self._submit(partial(self._heard_again, t))
            return
        reason = dropout_reason(t, alive, now, self.fleet.lost_after_s)
        if reason is not None:
            self._dropout(t, reason, now)
            return
        tel = t.telemetry() or {}
        if t.status == READY and tel.get("armed"):
            t.status = FLYING
        if t.name not in self.mission_first and _mission_flying(t):  # as its ChangeMission's first tick saw it
            self.mission_first[t.name] = (tel.get("autopilot_time_s"), tel.get("battery_remaining_pct"))

    def _route_in_flight(self, vehicle: Any) -> RouteParameters:
        """What its own check of an in-flight change will plan with (ChangeMission: flown_parameters, from the
        charge and the autopilot's clock when its mission first flew), its reserve raised by what
        REPLAN_MARGIN_S of flight drains: it checks the change a little after the plan, on less charge."""
        planned = vehicle.route_parameters()
        track = next((t for t in self.tracks if t.name == vehicle.name), None)
        tel = (track.telemetry() if track is not None else None) or {}
        clock, charge = self.mission_first.get(vehicle.name, (None, None))
        now_clock, now_charge = tel.get("autopilot_time_s"), tel.get("battery_remaining_pct")
        flown_s = now_clock - clock if clock is not None and now_clock is not None and now_clock >= clock else 0.0
        used = charge - now_charge if charge is not None and now_charge is not None else 0.0
        changes = vehicle.mission.parameters_of(LeafRole.CHANGES) if vehicle.mission is not None else None
        low = float((changes or {}).get("battery_low_pct", 25.0))
        params = flown_parameters(planned, flown_s, used, low)
        margin = 100.0 * REPLAN_MARGIN_S / (params.endurance_min * 60.0)
        return replace(params, battery_reserve_pct=params.battery_reserve_pct + margin)

    def _gone(self, t: VehicleTrack, now: float) -> bool:
        """A vehicle dropped out whose API has not answered for GONE_AFTER lost_after_s: not waited for."""
        return bool(t.last_ok) and now - t.last_ok > GONE_AFTER * self.fleet.lost_after_s

    def _down_after_flight(self, t: VehicleTrack) -> bool:
        tel = t.telemetry() or {}
        if bool(t.track) and not tel.get("armed") and bool(tel.get("on_ground")):
            return True
        # An executive the coordinator did not start: its API closes with its run, often before a state on the
        # ground; last seen on its way home with every PoI given reached, it has done its part.
        return (t.executive is not None and not t.executive.started and bool(t.track) and not t.left()
                and no_poi_left(t) and monotonic() - t.last_ok > API_CLOSED_S)

    def _dropout(self, t: VehicleTrack, reason: str, event: float) -> None:
        t.status, t.reason, t.dropped_at = DROPPED_OUT, reason, event
        if t.executive is not None and not t.executive.started and not t.assigned:
            t.assigned = list(self.plan["routes"].get(t.name) or ())  # its share, never taken: for the others
        if t.executive is not None:  # its last count, read again: a PoI reached just now is not flown again
            try:
                t.reached |= t.reached_now(t.executive.client(timeout_s=1.0).state())
            except ApiError:
                pass
        self.log.write("dropout", f"{t.name} dropped out: {reason}; {len(t.left())} of its PoIs not reached",
                       vehicle=t.name, left=t.left(), reached=sorted(t.reached))
        self._replanning += 1
        with self._queue_lock:
            self._dropped.append((t, reason, event))
            idle, self._replan_running = not self._replan_running, True
        if idle:
            self._submit(self._replan_dropped)

    def _replan_dropped(self) -> None:
        """The re-plan queue: every drop-out seen while a re-plan ran is planned together in the next one, one
        solve for all of them, not one solve each after the other."""
        while True:
            with self._queue_lock:
                batch, self._dropped = self._dropped, []
                if not batch:
                    self._replan_running = False
                    return
            try:
                self._replan(batch)
            except Exception as exc:  # logged as any job's failure; the queue goes on
                log.exception("re-plan failed")
                self.log.write("error", f"_replan failed: {exc!r}")
            finally:
                self._replanning -= len(batch)

    def _replan(self, batch: list[Dropped]) -> None:
        """The PoIs not reached of every vehicle in ``batch`` over the others still flying, in one
        re-allocation (executive.fleet.reallocations); logged as one re-allocation for each."""
        self._settle([t for t, _, _ in batch])
        dropped, reason, first = reallocations.together(batch)
        with self._planner_lock:
            began = monotonic()
            survivors = self._survivors(batch[0][0])
            routes = {v.name: self._route_in_flight(v) for v in self.fleet.vehicles}
            limits = {v.name: v.limits() for v in self.fleet.vehicles}
            r = reallocate(dropped, reason, first, survivors,
                           lambda s: start_of(s, routes[s.name], self.homes.get(s.name, (0.0, 0.0)), self.pois,
                                              limits[s.name]),
                           self.pois, allocate, self.fleet.objective,
                           min(self.fleet.time_limit_s, REPLAN_TIME_LIMIT_S), self.fleet.work.survey,
                           able=lambda v: self._able(v) or self._on_ground(v) or self._unarmed(v),
                           sleep=self._ask_after, on_ground=lambda v: self._on_ground(v) or self._unarmed(v))
            for each, (t, _, event) in zip(reallocations.shares(r, batch), batch):
                each.waited_s += sum(max(0.0, min(end, began) - max(start, event)) for start, end in self._asking)
                if not t.result:  # silent: presumed to fly them too
                    possibly_twice(each, self.silent.reckoning(t, self._vehicle(t.name).route_parameters(),
                                                               self.homes.get(t.name), self.pois), survivors, event)
                self.reallocations.append(each)
                reallocations.write(self.log, each, self.uncovered)
            self.save()

    def _ask_after(self, seconds: float) -> None:
        start = monotonic()
        runtime.sleep(seconds)
        self._asking.append((start, monotonic()))

    def _settle(self, batch: Sequence[VehicleTrack]) -> None:
        """For the vehicles whose own emergency is in charge while they still fly their mission's mode: wait
        (SETTLE_S at most, for the batch together) for their states to show the failsafe's mode, then take their
        counts again. Their polls go on meanwhile (and _update adds what they reached). A state not answered
        afresh (an API silent, an executive killed) is not waited for."""
        end = monotonic() + SETTLE_S
        waiting = list(batch)
        while waiting and monotonic() < end:
            waiting = [t for t in waiting if self._still_in_mission(t)]
            if waiting:
                runtime.sleep(TICK_S)
        for t in batch:
            state, _ = t.snapshot()
            if state is not None:
                t.reached |= t.reached_now(state)

    @staticmethod
    def _still_in_mission(t: VehicleTrack) -> bool:
        state, last_ok = t.snapshot()
        if state is None or monotonic() - last_ok > STATE_FRESH_S:
            return False
        telemetry = state.get("telemetry") or {}
        flavour = flavour_of(telemetry.get("mav_autopilot"), telemetry.get("vehicle_type"))
        return bool((state.get("emergency") or {}).get("in_charge")) and bool(telemetry.get("armed")) \
            and telemetry.get("mode") == flavour.roles.mission

    def _heard_again(self, t: VehicleTrack) -> None:
        """A silent vehicle's API answers again, its mission flying: its PoIs ahead are its own again."""
        with self._planner_lock:
            skipped = its_own_again(t, self.tracks)
            kept = still_taken(t, self.tracks)
            t.status, t.reason, t.dropped_at = FLYING, None, None
            for i in t.left():  # its own again, whoever took them or none
                self.uncovered.pop(i, None)
            self.log.write("heard_again", f"{t.name} answers again, flying its mission: tracked from its state; "
                           + ("; ".join([*(f"{n} skipped {len(v)} of its PoIs" for n, v in skipped.items()),
                                         *(f"{n} did not skip {len(v)} of its PoIs: both fly them"
                                           for n, v in kept.items())])
                              or "no PoI of its taken by another"), vehicle=t.name,
                           skipped=skipped, kept=kept)
            self.save()

    def _survivors(self, dropped: VehicleTrack) -> list[VehicleTrack]:
        """The vehicles that can take more, at once, none waited for: flying their mission (no emergency in charge,
        PoIs of their own ahead; one on its way home refuses: its mission reached its last item), or on the ground
        still (waiting for the release, for a turn to take off, arming: their ChangeOnGround takes PoIs, checked
        with the full pack). One just armed and climbing refuses for the moment, and is asked again."""
        return [s for s in self.tracks if s is not dropped and (self._may_take(s) or self._on_ground(s))]

    def _on_ground(self, s: VehicleTrack) -> bool:
        """Not yet in the air, its executive up: its mission takes PoIs before take-off (ChangeOnGround)."""
        return s.status == READY and s.executive is not None and not s.emergency()

    def _unarmed(self, s: VehicleTrack) -> bool:
        """Released and not yet armed (waiting for its autopilot's position, or its turn): its mission takes PoIs
        before take-off (ChangeOnGround) once its autopilot has a position."""
        return self._may_take(s) and not (s.telemetry() or {}).get("armed")

    @staticmethod
    def _may_take(s: VehicleTrack) -> bool:
        return s.status in (FLYING, PAUSED) and s.executive is not None and not s.emergency() \
            and not _heading_home(s)

    def _able(self, s: VehicleTrack) -> bool:
        """It takes PoIs now: flying its mission in the air, no emergency in charge, PoIs of its own ahead."""
        return self._may_take(s) and bool((s.telemetry() or {}).get("armed")) and _mission_flying(s)

    def _vehicle(self, name: str) -> Any:
        return next(v for v in self.fleet.vehicles if v.name == name)

    def _ways(self, homeward: set[str]) -> dict[str, tuple[float, float]]:
        """The point each vehicle flies to next: its next PoI not reached (its API's plan), else (or on its way
        home) its home."""
        ways = {}
        for t in self.tracks:
            left = [] if t.name in homeward else route_left(t.state, t.numbers, t.reached)
            if left:
                ways[t.name] = (left[0][1], left[0][2])
            elif t.name in self.homes:
                ways[t.name] = self.homes[t.name]
        return ways

    def _separation(self) -> None:
        # Not one whose run has ended: its last state may have been read before it showed itself down.
        # A silent vehicle where its dead reckoning puts it (executive.fleet.silent).
        positions, silent_home = self.silent.positions(self.tracks, monotonic(), lambda n: self._vehicle(n)
                                                       .route_parameters(), self.homes, self.pois, _ended)
        # On its way home too (its mission's last item under way): its API takes a pause there (ChangeMission).
        # One an emergency has taken is never asked; it is on its way home (or down) for the others' landings.
        may_hold = {t.name for t in self.tracks if t.status in (FLYING, PAUSED) and not t.emergency()}
        homeward = {t.name for t in self.tracks if _heading_home(t) or t.emergency()} | silent_home
        excused = self.silent_landings.step(
            {n: o for n, o in self.watch.held.items() if n in self.watch.landing}, set(self.silent.reckonings),
            {t.name: (t.telemetry() or {}).get("battery_remaining_pct") for t in self.tracks},
            lambda n: floor_pct(self._vehicle(n)), self.log.write)
        now = monotonic()
        hold, release = self.watch.step(positions, may_hold, homeward, excused,
                                        turns.columns(self.takeoffs, self.tracks, now), now, self._ways(homeward))
        for pair in hold:
            name = pair.second.name
            if name in self._pending:
                continue
            self._pending.add(name)
            self._submit(partial(self._hold, pair))
        for name in release:
            if name in self._pending:
                continue
            self._pending.add(name)
            self._submit(partial(self._let_go, name))

    def _track(self, name: str) -> VehicleTrack:
        return next(t for t in self.tracks if t.name == name)

    def _hold(self, pair: Any) -> None:
        t = self._track(pair.second.name)
        try:
            assert t.executive is not None
            answer = leases.pause(self, t)
            why = "landing" if pair.landing else "separation"
            if answer.accepted:
                self.leases.placed(leases.PAUSE, t.name, monotonic())
                self.watch.took(pair)
                t.status, t.held_by = PAUSED, pair.first.name
                said = (f"{t.name} holds on its layer to land after {pair.first.name}" if pair.landing
                        else f"{t.name} held") + (f": {pair.horizontal_m:.1f} m from {pair.first.name} "
                                                  f"horizontally, {pair.vertical_m:.1f} m vertically")
                closing = [f"{what} {speed:.1f} m/s" for what, speed in
                           (("closing", pair.closing_mps), ("climbing towards it", pair.climbing_mps)) if speed > 0]
                self.log.write("pause", said + (f" ({', '.join(closing)})" if closing and not pair.landing else ""),
                               vehicle=t.name, other=pair.first.name, why=why,
                               horizontal_m=round(pair.horizontal_m, 1), vertical_m=round(pair.vertical_m, 1),
                               closing_mps=round(pair.closing_mps, 2), climbing_mps=round(pair.climbing_mps, 2))
            else:
                self.log.write("refused", f"{t.name} not held ({pair.horizontal_m:.1f} m from {pair.first.name}): "
                               f"{answer.reason}", vehicle=t.name, other=pair.first.name, why=why)
        except ApiError as exc:
            log.info("pause of %s: %s", t.name, exc)
        finally:
            runtime.sleep(0.5)  # the API takes 2 writes a second
            self._pending.discard(t.name)

    def _let_go(self, name: str) -> None:
        t = self._track(name)
        try:
            assert t.executive is not None
            answer = t.executive.client().resume(wait_s=5, holder=FLEET)
            if answer.accepted or t.status != PAUSED or not (t.telemetry() or {}).get("armed"):
                self.watch.let_go(name)
                if t.status == PAUSED:
                    t.status = FLYING
                others = [str(h) for h in (answer.body or {}).get("held_by") or ()]  # an operator's pause stays
                t.held_by = ", ".join(others) or None
                said = (f"{name} let go ({answer.reason})" if not answer.accepted else
                        f"{name} clear again: the fleet's hold ended, still paused by {t.held_by}" if others else
                        f"{name} clear again: resumed")
                self.log.write("resume", said, vehicle=name, **({"held_by": others} if others else {}))
        except ApiError as exc:
            log.info("resume of %s: %s", name, exc)
        finally:
            runtime.sleep(0.5)
            self._pending.discard(name)

    def _submit(self, job: Callable[[], Any]) -> None:
        def logged() -> None:
            try:
                job()
            except Exception as exc:  # a job's failure is logged, in the coordinator's own log too; the watch goes on
                log.exception("fleet job failed")
                self.log.write("error", f"{getattr(job, 'func', job).__name__} failed: {exc!r}")
        self._writes.submit(logged)

    # -- the record ------------------------------------------------------------
    def save(self) -> None:
        with self._save_lock:
            self._save()

    def _save(self) -> None:
        run_folder.save(self)

    def restore(self) -> None:
        """A coordinator started again on a run folder: the plan and the vehicles as the last one left them."""
        run_folder.restore(self)
        for t in self.tracks:  # released, waiting to take off in turn: its hold lapsed, it took off by itself
            t.status = FLYING if self.released_at and t.status == READY and leases.started(t.state) \
                else t.status
        waiting = [t.name for t in self.tracks if t.status == READY] if self.released_at else []
        self.leases.inherited = {(leases.PAUSE, n) for n in self.watch.held} | {(leases.TURN, n) for n in waiting}
        if waiting:  # still on the ground to take off in turn: the others count as released now
            self.takeoffs = TakeOffs.of(self.fleet, self.homes)
            self.takeoffs.resume(waiting, [t.name for t in self.tracks if t.name not in waiting], monotonic())

    # -- the fleet's page --------------------------------------------------------
    def document(self) -> dict[str, Any]:
        """What the fleet's live page draws (FLEET.md)."""
        return run_folder.document(self)

    def close(self) -> None:
        self._writes.shutdown(wait=True)
        self.log.close()


def _mission_flying(v: VehicleTrack) -> bool:
    """Its ChangeMission runs (the leaf that takes added PoIs): the tree says so."""
    return any(n.get("class") == "ChangeMission" and n.get("status") == "RUNNING"
               for n in (v.state or {}).get("tree") or ())
