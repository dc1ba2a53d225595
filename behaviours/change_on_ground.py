"""ChangeOnGround: carry out the onboard API's PoIs added or skipped before take-off."""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

from behaviours.base import Leaf, Status
from behaviours.mission_swap import MissionSwap, Swapped, SwapResult
from executive.mavlink.mission_transfer import TIMEOUT_PORTS, TransferTimeouts
from executive.mission.changes import MissionChanges, Replanned, replan
from executive.mission.ground_changes import GroundChange, before_plan, on_the_ground
from executive.mission.route.estimate import RouteParameters
from executive.mission.route.solver import METHODS, RoutePlan
from executive.mission.types import END_ACTIONS, MissionPlan, Poi, PoiUse
from executive.schema.counts import counted
from executive.schema.ports import Output, Port, reads, updates
from executive.schema.yaml_source import Problems
from executive.tree.blackboard import MissionContext
from executive.tree.registry import LeafRole
from executive.tree.requests import ChangeRequest, RequestKind
from executive.vehicle.readiness import take_off_point

log = logging.getLogger("bt_exec.behaviours")
_DEFAULTS = RouteParameters(altitude_m=0.0)


class ChangeOnGround(Leaf):
    """Takes the onboard API's PoIs added (``POST /pois``) and skipped (``POST /pois/{n}/skip``) before take-off,
    one request at a time, and answers each, accepted or refused with the reason; a pause, a resume or an abort is
    refused (nothing flies yet). Each change is held to the checks of a change in flight (ChangeMission) with the
    full pack: an added PoI to the mission's fence as ``bt-exec check`` holds a file's, the whole route, planned
    from the take-off point by PlanRoute's planner and estimate (this leaf's route ports, or the route planned),
    to the charge less ``battery_reserve_pct``; refused, nothing changes.

    - Before the route is planned (waiting for the autopilot, the fleet's release, a turn to take off): the change
      joins the mission's PoIs (``ground_changes``: the PoIs to fly and their numbers), which ReadPOIs, PlanRoute
      and BuildMission then plan and build; ChangeMission's ``mission_changes`` starts from its record.
    - Once the mission is built (and uploaded): the PoIs are planned again from the take-off point, as a change in
      flight plans them (executive.mission.changes.replan), the new mission uploaded and read back (the same
      policy as UploadMission) before the start. An upload that fails puts the old mission back, and the request
      is refused with the reason.

    Each PoI keeps one number for the flight: the file's, and for an added PoI the next after the highest so far.

    Reads ``telemetry``, ``requests``, ``mission`` (its PoIs, fence and PoI numbers), ``ground_changes`` (the
    changes so far), and once planned ``mission_plan``, ``route``, ``pois``, ``mission_changes``. Writes
    ``ground_changes`` (before the plan), and ``mission_plan``, ``route``, ``pois``, ``mission_changes`` (after
    it). Acts through the vehicle interface (the upload).

    RUNNING: taking requests (beside a stage that waits), or one is under way. SUCCESS (``waits: false``, a stage of
    its own before Arm): no request waits and none is under way, so the vehicle arms and starts the mission on
    board (never uploading while armed: ArduCopter and PX4 disarm an idle vehicle after 10 s). FAILURE: a new
    mission failed and the old one could not be put back.
    """

    acts = True
    roles = (LeafRole.GROUND_CHANGES,)
    ports = (
        reads("requests", "requests", of=tuple[ChangeRequest, ...], doc="the onboard API's requests, not answered"),
        reads("mission", "mission", of=MissionContext, doc="the mission: its PoIs, fence, PoI numbers"),
        updates("ground", "ground_changes", of=GroundChange,
                doc="the PoIs changed before the route was planned (ReadPOIs reads them)"),
        updates("plan", "mission_plan", of=MissionPlan, role=Output.MISSION_PLAN,
                doc="the mission once built; replaced by a change"),
        updates("route", "route", of=RoutePlan, role=Output.ROUTE, doc="the route once planned; planned again"),
        updates("pois", "pois", of=list[Poi], role=Output.POIS, doc="the PoIs once planned, in flight order"),
        updates("changes", "mission_changes", of=MissionChanges, role=Output.MISSION_CHANGES,
                doc="every change, and who each PoI is"),
        Port("waits", bool, True, "true: take requests until halted (beside a stage that waits); false: a stage "
             "of its own, SUCCESS once none waits and none is under way"),
        Port("method", str, _DEFAULTS.method, "PlanRoute's: best, nearest or as-given", choices=METHODS),
        Port("end", str, _DEFAULTS.end, "PlanRoute's: rtl or land", choices=END_ACTIONS),
        Port("altitude_m", float, 30.0, "PlanRoute's cruise altitude above home", minimum=1.0, maximum=10000.0),
        Port("hold_s", float, _DEFAULTS.hold_s, "PlanRoute's hover time at each PoI", minimum=0.0),
        Port("cruise_speed_mps", float, _DEFAULTS.cruise_speed_mps, "PlanRoute's horizontal speed", minimum=0.1),
        Port("endurance_min", float, _DEFAULTS.endurance_min, "PlanRoute's flight time on a full pack", minimum=0.1),
        Port("battery_reserve_pct", float, _DEFAULTS.battery_reserve_pct, "PlanRoute's charge left on landing",
             minimum=0.0, maximum=100.0),
        Port("transit_layer", bool, _DEFAULTS.transit_layer, "PlanRoute's: every leg at altitude_m"),
        Port("max_distance_m", float, _DEFAULTS.max_distance_m, "PlanRoute's radius from home (0: no limit)",
             minimum=0.0),
        Port("replan", str, "on_new_poi", "on_new_poi: add and skip are taken; off: refused",
             choices=("on_new_poi", "off")),
        Port("max_added_pois", int, 20, "PoIs that may be added in one flight", minimum=0),
        Port("verify", bool, True, "read each new mission back and compare"),
        *TIMEOUT_PORTS,
    )

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self.has_run = False  # the request desk holds requests for a ChangeOnGround still ahead

    def initialise(self) -> None:
        self.has_run = True
        self._request: ChangeRequest | None = None
        self._swap: MissionSwap | None = None
        self._new: Replanned | None = None
        self.feedback_message = "taking PoIs added or skipped before take-off"

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status == Status.INVALID and self._request is not None:
            if self._swap is not None:
                self._swap = None
                log.error("halted during a mission upload on the ground: the mission on board may be incomplete")
            self._answer(False, "the mission was interrupted (an emergency, or the link) before it was done")

    def update(self) -> Status:
        if self._swap is not None:
            done = self._swap.poll()
            self.feedback_message = self._swap.note
            return Status.RUNNING if done is None else self._swapped(done)
        for req in [r for r in self.registered("requests") if r.pending]:
            self._begin(req)
            if self._request is not None:  # an upload under way
                return Status.RUNNING
        return Status.RUNNING if self.p.waits else Status.SUCCESS

    def _begin(self, req: ChangeRequest) -> None:
        self._request = req
        if req.kind not in (RequestKind.ADD_POIS, RequestKind.SKIP):
            self._answer(False, f"the mission has not started: {req.kind} is taken once it flies (PoIs may be "
                                f"added or skipped now)")
        elif self.p.replan == "off":
            self._answer(False, "this mission takes no PoIs added or skipped (replan: off)")
        elif take_off_point(self.telemetry) is None:
            self._answer(False, "no home or position yet to plan from (HOME_POSITION, GLOBAL_POSITION_INT): "
                                "the mission is not being flown now; ask again once the autopilot has a position")
        elif self.optional("plan") is None:
            self._join(req)
        else:
            self._replan(req)

    # -- before the plan: the change joins the mission's PoIs ---------------------------------------------------
    def _join(self, req: ChangeRequest) -> None:
        ctx: MissionContext = self.bb.mission
        ground: GroundChange | None = self.optional("ground")
        try:
            document = ctx.document or ctx.pois_source.load()
        except Problems as exc:
            self._answer(False, f"cannot read the mission's PoIs: {exc.errors[0]}")
            return
        if ctx.pois_source.use == PoiUse.MISSION and document.is_mission:
            self._answer(False, "this mission is flown as its file has it: it cannot be planned again")
            return
        if req.ordered and not (document.ordered or self.p.method == "as-given"):
            # PlanRoute would put a survey's points in its own order, their camera triggers with them.
            self._answer(False, "survey work (ordered) joins a route planned in its own order only once the route "
                                "is planned: the mission is not being flown now; ask again")
            return
        t = self.telemetry
        start = take_off_point(t)
        assert start is not None
        pois, numbers = (ground.pois, ground.numbers) if ground is not None else (document.pois, ctx.poi_numbers)
        try:
            change = before_plan(
                pois, numbers, ground.record if ground is not None else None, add=req.pois,
                skip=req.poi if req.kind is RequestKind.SKIP else None, start=start, home=t.home,
                params=RouteParameters.from_ports(vars(self.p)), charge_pct=t.battery_remaining_pct,
                fence=ctx.geofence, max_added=self.p.max_added_pois,
                keep_order=document.ordered or self.p.method == "as-given", ordered=req.ordered,
                why=f"request {req.id}: {req.describe()} (on the ground)")
        except ValueError as exc:
            if req.pois:  # kept, as not flown: the summary and the API list them
                kept = tuple(numbers) if numbers is not None else tuple(range(1, len(pois) + 1))
                record = ground.record if ground is not None else MissionChanges(kept, pois=tuple(pois))
                self.bb.ground = GroundChange(tuple(pois), kept, dataclasses.replace(
                    record, refused=record.refused + req.pois))
            self._answer(False, str(exc))
            return
        self.bb.ground = change
        log.info("mission changed on the ground (%s): %s to fly", change.record.history[-1].why,
                 counted(len(change.pois), "PoI"))
        self._answer(True, f"mission changed before take-off: PoIs {', '.join(map(str, change.numbers))} to fly")

    # -- once built: planned again and uploaded again before the start ------------------------------------------
    def _record(self) -> MissionChanges | None:
        changes = self.optional("changes")
        if changes is not None:
            return changes  # type: ignore[no-any-return]
        route, pois = self.optional("route"), self.optional("pois")
        if route is None or pois is None:
            return None
        return on_the_ground(self.bb.plan, pois, route, self.bb.mission, self.optional("ground"))

    def _replan(self, req: ChangeRequest) -> None:
        record, route = self._record(), self.optional("route")
        if record is None or route is None or route.parameters is None:
            self._answer(False, "this mission is flown as its file has it: it cannot be planned again")
            return
        t, ctx = self.telemetry, self.bb.mission
        start = take_off_point(t)
        assert start is not None
        try:
            self._new = replan(
                record, self.bb.plan, None, add=req.pois, skip=req.poi if req.kind is RequestKind.SKIP else None,
                position=start, home=t.home or start, autopilot=self.vehicle.autopilot,
                charge_pct=t.battery_remaining_pct, zones=ctx.geofence.shapes,
                landings=[(r.lat, r.lon) for r in ctx.geofence.rally], max_added=self.p.max_added_pois,
                why=f"request {req.id}: {req.describe()} (on the ground)", route_parameters=route.parameters,
                fence=ctx.geofence, keep_order=route.method == "as-given", ordered=req.ordered)
        except ValueError as exc:
            if req.pois:
                self.bb.changes = dataclasses.replace(record, refused=record.refused + req.pois)
            self._answer(False, str(exc).replace("the rest of the route would need", "the route would need"))
            return
        timeouts = TransferTimeouts(self.p.timeout_s, self.p.item_timeout_s, self.p.retries)
        self._swap = MissionSwap(self.vehicle, self.bb.plan.items, self._new.plan.items, timeouts, self.p.verify)
        self.cancel_on_halt = [self._swap]
        self.feedback_message = self._swap.note

    def _swapped(self, done: SwapResult) -> Status:
        """The new mission's upload ended: what it means here."""
        self._swap, new, self._new = None, self._new, None
        if done.swapped is Swapped.NEITHER:
            log.error("the mission could not be put back on the ground (%s)", done.restore_error)
            self._answer(False, done.why + f"; the mission before could not be put back: {done.restore_error}")
            self.feedback_message = f"old mission not restored ({done.restore_error})"
            return Status.FAILURE
        if done.swapped is Swapped.OLD:
            self._answer(False, done.why + "; the mission before was put back")
            return self.update()
        assert new is not None
        self.vehicle.mission_replaced()
        self.bb.plan, self.bb.route, self.bb.changes = new.plan, new.route, new.changes
        self.bb.pois = list(new.changes.pois)
        log.info("mission changed on the ground (%s): %d items, %s to fly", new.changes.history[-1].why,
                 len(new.plan.items), counted(len(new.changes.ids), "PoI"))
        self._answer(True, f"mission changed before take-off: PoIs {', '.join(map(str, new.changes.ids))} to fly, "
                           f"in that order (uploaded again)")
        return self.update()

    def _answer(self, ok: bool, reason: str) -> None:
        req, self._request = self._request, None
        if req is not None:
            (req.accept if ok else req.refuse)(reason)
            self.feedback_message = f"request {req.id} {'accepted' if ok else 'refused'}"
