"""ChangeMission: carry out the onboard API's requests while the mission flies (add PoIs, skip, pause, resume,
abort)."""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step
from behaviours.mission_swap import MissionSwap, Swapped, SwapResult
from executive.mavlink.mission_transfer import TIMEOUT_PORTS, TransferTimeouts
from executive.mission.changes import MissionChanges, Replanned, flown_parameters, load_planner, replan
from executive.mission.ground_changes import GroundChange, on_the_ground
from executive.mission.pause_holds import LAPSED, OPERATOR, PauseHolds
from executive.mission.progress import Progress
from executive.mission.route.estimate import RouteParameters
from executive.mission.route.solver import RoutePlan
from executive.mission.types import EndAction, MissionPlan, Poi
from executive.schema.counts import counted
from executive.schema.ports import Output, Port, reads, updates, writes
from executive.tree.blackboard import MissionContext
from executive.tree.registry import LeafRole
from executive.tree.requests import ChangeRequest, RequestKind

log = logging.getLogger("bt_exec.behaviours")

MODE_RETRY_S = 2.0
MODE_TIMEOUT_S = 10.0
SET_CURRENT_RETRY_S = 1.0
SET_CURRENT_TIMEOUT_S = 6.0


class ChangeMission(Leaf):
    """Takes the requests the runner hands the tree (``requests``: from the onboard API) one at a time while the
    mission flies, and answers each, accepted or refused with the reason.

    - add PoIs, skip a PoI: the PoIs not yet reached (less the one skipped) and the new ones are planned again
      from where the vehicle is (the route's own parameters, its fence zones, ending as the mission ends; a
      route flown in its file's order, a survey's, keeps that order, and PoIs added ``ordered``, a survey's
      transects with their camera triggers, are flown in theirs after the PoIs left), each
      added PoI first held to the mission's fence as ``bt-exec check`` holds a file's (the ceiling, the radius
      from home, the zones: refused with check's reason, and nothing sent), the
      rest of the flight held to the charge left less the reserve (refused with the numbers, and nothing sent):
      at the rate the pack has drained in this flight where that is faster than the planned endurance, and
      ending 5 % above ``battery_low_pct`` (BatteryLow would otherwise call it home at the end),
      then uploaded in the air and read back (the same policy as UploadMission), and the vehicle sent on to the
      new plan's first waypoint with MISSION_SET_CURRENT until MISSION_CURRENT shows it: ArduPilot flies its
      current item to its end whatever the new numbering, so the current item is always set. Never a re-arm,
      never a MISSION_START. An upload that fails puts the old plan back.
    - pause: the autopilot's hold mode (ArduCopter BRAKE, PX4 HOLD) until the HEARTBEAT shows it; resume: the
      mission mode again, which goes on at the current item. A pause with a lease (``for_s``: the fleet's
      coordinator pauses so) resumes by itself once the lease runs out (on this leaf's clock, from the pause's
      acceptance), unless another pause renews it first: whoever placed the hold stopped renewing it (it died),
      and a vehicle must not hover until its pack runs low. A pause without a lease holds until a resume; a
      lease never shortens it. Each pause has its holder (``holder``; none named: the operator's; the fleet's
      coordinator is ``fleet``), and the mission goes on only once every holder's hold has ended: a resume ends
      its own holder's (where another is left: accepted, still paused, saying whose), or every one with ``all``.
    - abort: RTL or LAND; once shown, SUCCESS, and the mission's end follows (the tree's next stages).
    - once the mission's final item is under way (as MonitorMission tells it: the RTL or LAND item current, or a
      plan that does not land done), on the way home or down: a pause, a resume and an abort are taken; a change
      of the PoIs under way then is stopped and refused, and a new one refused with that reason. A pause there
      holds where the vehicle is, on its layer (the same hold mode); its resume goes back to the mode flown when
      paused: ArduCopter's AUTO (the RTL or LAND item runs on: RTL climbs to RTL_ALT first if below it), PX4's
      AUTO.RTL or AUTO.LAND (its mission left AUTO.MISSION for it).

    Each PoI keeps its number through every change (``mission_changes``: which PoI each waypoint is, those
    reached under earlier plans, added, skipped, and the history), so none is counted twice or lost.

    With ``replan`` on and an onboard API serving the flight, its setup (before the flight) loads what
    re-planning plans with (numpy, pyproj), so that the first change does not hold the tick, and the emergencies
    with it, while they load; a flight no request can reach never loads them.

    Reads ``telemetry``, ``requests``, ``pois``, ``mission``, ``mission_plan``, ``progress``, ``route``,
    ``ground_changes`` (optional: ChangeOnGround's, its numbers and record are the flight's first). Writes
    ``mission_plan``, ``progress`` (a new plan starts from none reached), ``route``, ``mission_changes``, and
    ``mission_swapping`` (true from the new mission's acceptance, while it is read back and the vehicle sent on,
    until the plan is swapped: what the autopilot says of its mission then is of the new one, and neither this
    leaf nor MonitorMission reads it with the old plan). Acts through the vehicle interface.

    RUNNING: the mission flies (a request may be under way). SUCCESS: an abort's mode is shown. FAILURE: a
    change failed and the old plan could not be put back (the vehicle is sent home with RTL first).
    """

    acts = True
    roles = (LeafRole.CHANGES,)
    ports = (
        reads("requests", "requests", of=tuple[ChangeRequest, ...], doc="the onboard API's requests, not answered"),
        updates("plan", "mission_plan", of=MissionPlan, role=Output.MISSION_PLAN,
                doc="the mission flying; replaced by a change"),
        updates("progress", "progress", of=Progress, role=Output.PROGRESS,
                doc="MonitorMission's; a new plan starts from none"),
        updates("route", "route", of=RoutePlan, role=Output.ROUTE,
                doc="the route flying; its parameters plan the next"),
        reads("pois", "pois", of=list[Poi], doc="the PoIs as read (the route's order indexes them)"),
        reads("mission", "mission", of=MissionContext, doc="the fence zones, rally points, PoI numbers"),
        writes("changes", "mission_changes", of=MissionChanges, role=Output.MISSION_CHANGES,
               doc="every change, and who each PoI is"),
        writes("swapping", "mission_swapping", of=bool,
               doc="a new mission on board, the plan not yet swapped: what the autopilot says is of that one"),
        reads("ground", "ground_changes", of=GroundChange, doc="PoIs added or skipped before the route was planned "
              "(ChangeOnGround)", optional=True),
        Port("replan", str, "on_new_poi", "on_new_poi: add and skip plan the rest again; off: refused",
             choices=("on_new_poi", "off")),
        Port("max_added_pois", int, 20, "PoIs that may be added in one flight", minimum=0),
        Port("battery_low_pct", float, 25.0, "BatteryLow's threshold: the rest of the flight must end 5 % above it",
             minimum=0.0, maximum=100.0),
        Port("verify", bool, True, "read each new mission back and compare"),
        *TIMEOUT_PORTS,
    )

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        # Before the flight, not inside the tick of its first change; only where changes can come (an API serves).
        if self.p.replan != "off" and kwargs.get("serves_requests"):
            load_planner()
        self._first: float | None = None
        self._charge_at_first: float | None = None
        self._autopilot_at_first: float | None = None  # the autopilot's time since boot then
        # Who holds the pause, until when (this leaf's clock). Kept across a re-entry (a link outage): the
        # vehicle may still hold, and its leases run on.
        self._holds = PauseHolds()
        self._lapsing = False  # the mission mode switched to by a lease run out, no request's

    def initialise(self) -> None:
        self._request: ChangeRequest | None = None
        self._mode: str | None = None
        self._mode_command: RetriedCommand | None = None
        self._swap: MissionSwap | None = None
        self._swapping: bool | None = None  # what mission_swapping says
        self._new: Replanned | None = None
        self._current_due = 0.0
        self._aborting = False
        self._old_current: int | None = None
        self._ending = False
        self._resume_mode: str | None = None  # on the way home: the mode a pause there interrupted
        self._lapsing = False
        self._started = self.now
        if self._first is None:  # the first time the mission flies; a link outage re-enters it later
            t = self.telemetry
            self._first, self._charge_at_first, self._autopilot_at_first = \
                self.now, t.battery_remaining_pct, t.autopilot_time_s
        ctx = self.bb.mission
        changed = ctx.changed_in_flight
        if not self.bb.exists("changes") and changed is not None and self.bb.plan is changed.plan:
            self.bb.changes, self.bb.route = changed.changes, changed.route  # attached after a restart
        elif not self.bb.exists("changes") and self.bb.exists("route"):
            self.bb.changes = on_the_ground(self.bb.plan, self.bb.pois, self.bb.route, ctx, self.optional("ground"))
        self.feedback_message = "taking requests"

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status == Status.INVALID:
            self._stop("the mission was interrupted (an emergency, or the link) before it was done")
        if self._swapping:
            self.bb.swapping = self._swapping = False

    def _stop(self, why: str) -> None:
        """Cancel the request under way (its command or transfer) and refuse it with ``why``."""
        for handle in (self._mode_command, self._swap):
            if handle is not None:
                handle.cancel()
        req = self._request
        if req is not None and req.kind is RequestKind.PAUSE and self._mode == self.vehicle.modes.pause:
            # Its DO_SET_MODE may have been taken before the link dropped: back, a vehicle holding in the pause's
            # mode holds for nobody's refused pause. Its lease runs on (the mission resumed when it runs out); a
            # pause without one resumes at once (seed 7, mission 25: a fleet's pause cut by a 5 s outage on the
            # way home left PX4 in Hold, and it hovered until WaitLanded gave up 900 s on, still in the air).
            self._holds.take((req.holder or OPERATOR) if req.for_s else LAPSED, self.now, req.for_s or 0.0)
        self._mode, self._mode_command, self._swap, self._new = None, None, None, None
        if self._lapsing:  # the resume after a lease, cut short (a link outage): tried again once re-entered
            self._lapsing = False
            self._holds.take(LAPSED, self.now, 0.0)
        if self._request is not None:
            self._request.refuse(why)
            self._request = None

    def _final_item(self) -> bool:
        """The plan's final item is under way: MonitorMission's SUCCESS (the RTL or LAND item current, or the
        last item of a plan that does not land done)."""
        plan: MissionPlan = self.registered("plan")
        t = self.telemetry
        if self._new_on_board():
            return False  # what MISSION_CURRENT says is of the new mission, not of this plan
        if plan.lands:
            return t.mission_current_seq is not None and plan.end_seq <= t.mission_current_seq < len(plan.items)
        return plan.end_seq in t.mission_reached or t.mission_state == mavlink.MISSION_STATE_COMPLETE

    def _new_on_board(self) -> bool:
        """The new mission is on board and the plan not yet swapped: read back, or the vehicle being sent on."""
        if self._swap is not None:
            return self._swap.new_on_board
        return self._new is not None

    def update(self) -> Status:
        status = self._update()
        swapping = self._new_on_board()
        if swapping != self._swapping:
            self.bb.swapping = self._swapping = swapping
        return status

    def _update(self) -> Status:
        if not self._ending and not self._aborting and self._final_item():
            self._ending = True
            if self._request is not None and self._request.kind in (RequestKind.ADD_POIS, RequestKind.SKIP):
                self._stop("the mission reached its final item before this was done: only a pause, a resume or "
                           "an abort is taken now")
        if self._request is None and self._mode is None and not self._lease_ran_out():
            waiting = [r for r in self.registered("requests") if r.pending]
            if not waiting:
                return Status.SUCCESS if self._aborting else Status.RUNNING
            self._begin(waiting[0])
            if self._request is None:  # answered at once
                return Status.SUCCESS if self._aborting else Status.RUNNING
        if self._mode is not None:
            return self._drive_mode()
        if self._swap is not None:
            done = self._swap.poll()
            self.feedback_message = self._swap.note
            return Status.RUNNING if done is None else self._swapped(done)
        return self._drive_current()

    # -- starting a request --------------------------------------------------
    def _begin(self, req: ChangeRequest) -> None:
        self._request, self._started = req, self.now
        self._old_current = self.telemetry.mission_current_seq
        modes = self.vehicle.modes
        if self._ending and req.kind not in (RequestKind.ABORT, RequestKind.PAUSE, RequestKind.RESUME):
            self._answer(False, f"every PoI is behind: the mission's final item is under way (mode "
                                f"{self.telemetry.mode or '?'}); only a pause, a resume or an abort (rtl or land) "
                                f"is taken now")
        elif req.kind is RequestKind.PAUSE:
            shown = self.telemetry.mode
            if shown != modes.pause:  # a hold left since (the pilot's mode) is no longer one to lengthen
                self._holds.clear()
            if self._ending and shown != modes.pause:
                # PX4's RTL item has left the mission mode, whatever its last HEARTBEAT said (_homeward_mode).
                self._resume_mode = self._homeward_mode() if shown == modes.mission else (
                    shown if shown in modes.mission_end else None)
            self._switch(modes.pause)
        elif req.kind is RequestKind.RESUME:
            others = [h for h in self._holds.holders if h != (req.holder or OPERATOR)]
            if others and not req.all_holds and self.telemetry.mode == modes.pause:
                req.held_by = tuple(self._holds.release(req.holder or OPERATOR))
                self._answer(True, f"{req.holder or OPERATOR}'s hold ended; still paused: held by "
                                   f"{self._holds.describe(self.now)}")
            else:
                self._switch(self._resumed_mode())
        elif req.kind is RequestKind.ABORT:
            self._switch(modes.rtl if req.action is EndAction.RTL else modes.land)
        elif req.kind in (RequestKind.ADD_POIS, RequestKind.SKIP):
            self._replan(req)
        else:
            self._answer(False, f"{req.kind} is not a change of the mission")

    def _resumed_mode(self) -> str:
        return self._resume_mode if self._ending and self._resume_mode else self._homeward_mode()

    def _lease_ran_out(self) -> bool:
        """A pause's lease has run out, no renewal come: the mission resumed (True: its mode switch under way)."""
        if not self._holds.lapsed(self.now):
            return False
        if self.telemetry.mode != self.vehicle.modes.pause:  # left the hold already (the pilot, a resume)
            return False
        log.warning("the pause's lease ran out, not renewed: resuming the mission (%s)", self._resumed_mode())
        self._started, self._lapsing = self.now, True
        self._switch(self._resumed_mode())
        return self._mode is not None

    def _homeward_mode(self) -> str:
        """The mode that flies the rest of the mission: on the way home, where no pause said which (the leaf
        entered again after a link outage), the autopilot's own RTL where its mission's end switches to it (PX4)."""
        modes, plan = self.vehicle.modes, self.registered("plan")
        if self._ending and modes.rtl in modes.mission_end and plan.lands and plan.end_seq < len(plan.items) \
                and plan.items[plan.end_seq].command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return modes.rtl
        return modes.mission

    def _switch(self, mode: str) -> None:
        if self.telemetry.mode == mode:
            self._aborting = self._aborting or (self._request is not None and self._request.kind is RequestKind.ABORT)
            self._answer(True, f"{mode} already")
            return
        self._mode = mode
        self._mode_command = RetriedCommand(MODE_RETRY_S)
        self.cancel_on_halt = [self._mode_command]
        self.feedback_message = f"switching to {mode}"

    def _replan(self, req: ChangeRequest) -> None:
        t = self.telemetry
        if self.p.replan == "off":
            self._answer(False, "this mission does not plan again in flight (replan: off)")
            return
        if not self.bb.exists("changes"):
            self._answer(False, "this mission is flown as its file has it: it cannot be planned again in flight")
            return
        home = t.home or self._takeoff_point()
        if t.lat_deg is None or t.lon_deg is None or home is None:
            self._answer(False, "no position or home to plan from (GLOBAL_POSITION_INT, HOME_POSITION)")
            return
        ctx: MissionContext = self.bb.mission
        route: RoutePlan = self.bb.route
        params = self._flown_parameters(route.parameters)
        try:
            self._new = replan(
                self.bb.changes, self.bb.plan, self.bb.progress if self.bb.exists("progress") else None,
                add=req.pois, skip=req.poi if req.kind is RequestKind.SKIP else None,
                position=(t.lat_deg, t.lon_deg), home=home, autopilot=self.vehicle.autopilot,
                charge_pct=t.battery_remaining_pct, zones=ctx.geofence.shapes,
                landings=[(r.lat, r.lon) for r in ctx.geofence.rally], max_added=self.p.max_added_pois,
                why=f"request {req.id}: {req.describe()}", at_s=self.now - (self._first or self.now),
                route_parameters=params, fence=ctx.geofence, keep_order=route.method == "as-given",
                ordered=req.ordered)
        except ValueError as exc:
            if req.pois:  # kept, as not flown: the summary and the API list them
                self.bb.changes = dataclasses.replace(self.bb.changes, refused=self.bb.changes.refused + req.pois)
            self._answer(False, str(exc))
            return
        self._start_swap(MissionSwap(self.vehicle, self.bb.plan.items, self._new.plan.items, self._timeouts(),
                                     self.p.verify))

    def _flown_parameters(self, planned: RouteParameters | None) -> RouteParameters | None:
        """The route's parameters as this flight has shown them (executive.mission.changes.flown_parameters: the
        endurance the pack has given so far, a reserve above BatteryLow's threshold)."""
        if planned is None:
            return None
        used = (self._charge_at_first or 0.0) - (self.telemetry.battery_remaining_pct or 0.0)
        return flown_parameters(planned, self._flown_s(), used, self.p.battery_low_pct)

    def _flown_s(self) -> float:
        """Seconds since the mission first flew on the autopilot's own clock (its time since boot,
        GLOBAL_POSITION_INT.time_boot_ms): the pack drains in those, also under SITL's or the simulator's
        ``--speedup``, where the machine's seconds are fewer. The executive's clock where the autopilot has not
        said its time, or has rebooted since (its time went back)."""
        now, first = self.telemetry.autopilot_time_s, self._autopilot_at_first
        if now is not None and first is not None and now >= first:
            return now - first
        return self.now - self._first if self._first is not None else 0.0

    def _takeoff_point(self) -> tuple[float, float] | None:
        """Where the plan took off, for a home the autopilot has not said again yet (ArduPilot resets it at arming)."""
        plan: MissionPlan = self.bb.plan
        take_off = next((it for it in plan.items if it.command == mavlink.MAV_CMD_NAV_TAKEOFF), None)
        return (take_off.lat_deg, take_off.lon_deg) if take_off is not None else None

    def _timeouts(self) -> TransferTimeouts:
        return TransferTimeouts(self.p.timeout_s, self.p.item_timeout_s, self.p.retries)

    def _start_swap(self, swap: MissionSwap) -> None:
        self._swap = swap
        self.cancel_on_halt = [swap]
        self.feedback_message = swap.note

    # -- carrying it out -------------------------------------------------------
    def _drive_mode(self) -> Status:
        assert self._mode_command is not None and self._mode is not None
        t = self.telemetry
        if t.mode == self._mode:
            self._aborting = self._aborting or (self._request is not None and self._request.kind is RequestKind.ABORT)
            self._answer(True, f"{self._mode} shown")
            return Status.SUCCESS if self._aborting else Status.RUNNING
        if self.timed_out(self._started, MODE_TIMEOUT_S, f"{self._mode} not shown"):
            self._answer(False, f"{self._mode} not shown after {MODE_TIMEOUT_S:g} s")
            return Status.RUNNING
        mode = self._mode
        step = self._mode_command.poll(t.time, lambda: self.vehicle.set_mode(mode))
        if step is Step.GAVE_UP:
            result = self._mode_command.result
            self._answer(False, f"{mode} refused: {result.name if result is not None else 'not in control'}")
        return Status.RUNNING

    def _swapped(self, done: SwapResult) -> Status:
        """The new mission's upload ended: what it means here."""
        self._swap = None
        if done.swapped is Swapped.NEITHER:
            self._new = None
            log.error("the mission could not be put back (%s): returning home", done.restore_error)
            self.vehicle.set_mode(self.vehicle.modes.rtl)
            self._answer(False, done.why + f"; the mission flying before could not be put back: "
                                           f"{done.restore_error}; returning home (RTL)")
            self.feedback_message = f"old mission not restored ({done.restore_error}): RTL"
            return Status.FAILURE
        if done.swapped is Swapped.OLD:
            self._new = None
            if self._old_current is not None:
                self.vehicle.set_mission_current(self._old_current)
            self._answer(False, done.why + "; the mission flying before was put back")
            return Status.RUNNING
        self._current_due = 0.0
        self._started = self.now
        return self._drive_current()

    def _drive_current(self) -> Status:
        new = self._new
        if new is None:  # the old plan put back: where it was
            return Status.RUNNING
        t = self.telemetry
        if t.mission_current_seq == new.first_seq:
            old: MissionPlan = self.bb.plan
            self.vehicle.mission_replaced()
            self.bb.plan, self.bb.route, self.bb.changes = new.plan, new.route, new.changes
            self.bb.progress = Progress(0, len(new.plan.poi_seqs), None)
            log.info("mission changed (%s): %d items, was %d; %s to fly, on to item %d", new.changes.history[
                -1].why, len(new.plan.items), len(old.items), counted(len(new.changes.ids), "PoI"), new.first_seq)
            self._new = None
            left = ", ".join(str(i) for i in new.changes.ids)
            self._answer(True, f"mission changed: PoIs {left} to fly, in that order")
            return Status.RUNNING
        if self.timed_out(self._started, SET_CURRENT_TIMEOUT_S, f"MISSION_CURRENT not {new.first_seq}"):
            # The new mission is on board, but the vehicle was not sent on: the old plan is no longer there.
            self._new = None
            self._start_swap(MissionSwap.put_back(
                self.vehicle, self.bb.plan.items, f"the vehicle did not go on to item {new.first_seq} of the new "
                                                  f"mission", self._timeouts(), self.p.verify))
            return Status.RUNNING
        if self.now >= self._current_due:
            self._current_due = self.now + SET_CURRENT_RETRY_S
            if not self.vehicle.set_mission_current(new.first_seq):
                self._new = None
                self._answer(False, "not in control of the vehicle")
        return Status.RUNNING

    def _answer(self, ok: bool, reason: str) -> None:
        req, switched = self._request, self._mode is not None
        self._request, self._mode, self._mode_command = None, None, None
        if self._lapsing:
            self._lapsing = False
            if not ok:  # still held: tried again
                log.error("resuming after the pause's lease ran out failed (%s): trying again", reason)
                self._holds.take(LAPSED, self.now, MODE_RETRY_S)
            self.feedback_message = "lease ran out: resumed" if ok else "lease ran out: resume not shown yet"
        if req is not None:
            if ok and req.kind is RequestKind.PAUSE:
                self._holds.take(req.holder or OPERATOR, self.now, req.for_s)
                if req.for_s is not None:
                    reason += f"; resumes by itself in {req.for_s:g} s unless paused again"
                if self._holds.holders != [req.holder or OPERATOR]:
                    reason += f"; held by {self._holds.describe(self.now)}"
            elif ok and req.kind is RequestKind.RESUME and (switched or
                                                            self.telemetry.mode != self.vehicle.modes.pause):
                self._holds.clear()  # the mission mode shown: every hold ended
            (req.accept if ok else req.refuse)(reason)
            self.feedback_message = f"request {req.id} {'accepted' if ok else 'refused'}"
