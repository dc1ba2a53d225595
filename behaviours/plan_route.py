"""PlanRoute: order the PoIs into a short route, and check the battery can fly it."""

from __future__ import annotations

import logging

from behaviours.base import Leaf, Status
from executive.mission.fence import Geofence
from executive.mission.files import MissionDocument
from executive.mission.limits import Limits, first_problem, takeoff_problem
from executive.mission.route.estimate import RouteParameters, battery_shortfall, far_pois_hint
from executive.mission.route.solver import METHODS, RoutePlan
from executive.mission.route.worker import RoutePlanning
from executive.mission.types import END_ACTIONS, Poi
from executive.schema.counts import counted
from executive.schema.ports import Output, Port, reads, updates, writes
from executive.tree.blackboard import MissionContext
from executive.tree.registry import LeafRole
from executive.vehicle.readiness import take_off_point

log = logging.getLogger("bt_exec.behaviours")
_DEFAULTS = RouteParameters(altitude_m=0.0)


class PlanRoute(Leaf):
    """Orders the PoIs to minimise the distance flown from the take-off point
    (:func:`executive.mission.route.solver.plan_route`: geodesics on WGS84; ``best`` is exact
    up to 12 PoIs), closed back home for ``end: rtl`` and open for ``end:
    land``. A mission file flown as it is (``use: mission``) and a survey grid keep their order.

    The planning runs in a worker process (:class:`executive.mission.route.worker.RoutePlanning`),
    so the tree keeps ticking, and its emergencies act, however long it takes.
    Then checks the flight before anything is uploaded: the take-off point inside the fence's zones, every PoI
    held to the mission's limits (:func:`executive.mission.limits.poi_problems`: ``max_distance_m`` of home,
    the fence's ceiling and zones), and the estimated flight time (climb, legs at
    ``cruise_speed_mps``, holds, return, descent) as a share of the pack's
    ``endurance_min`` no more than the charge left above ``battery_reserve_pct``.

    In the air already (``in_flight_at_start``) the route is planned the same
    way, from home, to know the mission this run would have flown; the
    battery is not held to a flight that is under way.

    With fence zones (the mission's fence), legs go around exclusion zones and stay inside inclusion ones, by
    ``fence_margin_m``, through extra waypoints (``route.detours``); the order is planned over those lengths.

    Reads ``telemetry`` (home or position: the take-off point; battery),
    ``pois``, ``file_mission`` (optional), ``pois_in_order`` (optional), ``in_flight_at_start`` (optional),
    ``mission`` (optional: its fence zones).
    Writes ``pois`` (in flight order), ``route`` (order, length, estimated time and battery).

    RUNNING: planning. SUCCESS: the route is planned and the battery covers it
    (or its charge is not reported: a warning says so). FAILURE: no take-off
    point yet, the take-off point or a PoI outside the fence, the planner failed, or not
    enough battery (the feedback gives the numbers).
    """

    roles = (LeafRole.PLAN_ROUTE,)
    ports = (
        updates("pois", "pois", of=list[Poi], role=Output.POIS, doc="the PoIs, put in flight order"),
        reads("file_mission", "file_mission", of=MissionDocument | None,
              doc="a mission file flown as it is keeps its order", optional=True),
        reads("in_order", "pois_in_order", of=bool, doc="a survey grid keeps its order", optional=True),
        reads("in_flight", "in_flight_at_start", of=bool,
              doc="already flying: the battery check is left out", optional=True),
        writes("route", "route", of=RoutePlan, role=Output.ROUTE, doc="the planned order, length and estimated flight"),
        Port("method", str, _DEFAULTS.method, "best (shortest), nearest (greedy) or as-given", choices=METHODS),
        Port("end", str, _DEFAULTS.end, "rtl: the route closes at home; land: it ends at the last PoI",
             choices=END_ACTIONS),
        Port("altitude_m", float, doc="cruise altitude above home, where a PoI gives none", minimum=1.0,
             maximum=10000.0),
        Port("hold_s", float, _DEFAULTS.hold_s, "hover time at each PoI, where a PoI gives none", minimum=0.0),
        Port("cruise_speed_mps", float, _DEFAULTS.cruise_speed_mps, "horizontal speed, for the estimate "
             "(ArduCopter WPNAV_SPEED, PX4 MPC_XY_CRUISE)", minimum=0.1),
        Port("climb_speed_mps", float, _DEFAULTS.climb_speed_mps, "climb rate, for the estimate", minimum=0.1),
        Port("descent_speed_mps", float, _DEFAULTS.descent_speed_mps, "descent rate, for the estimate",
             minimum=0.1),
        Port("endurance_min", float, _DEFAULTS.endurance_min, "flight time on a full pack", minimum=0.1),
        Port("battery_reserve_pct", float, _DEFAULTS.battery_reserve_pct, "charge that must be left on landing",
             minimum=0.0, maximum=100.0),
        Port("max_distance_m", float, _DEFAULTS.max_distance_m, "every PoI within this of home (0: no limit)",
             minimum=0.0),
        Port("fence_margin_m", float, _DEFAULTS.fence_margin_m, "how far legs keep from a fence zone's edge",
             minimum=0.0, maximum=1000.0),
        Port("transit_layer", bool, _DEFAULTS.transit_layer, "the estimate flies every leg at altitude_m, down to "
             "a PoI only over it, as BuildMission's transit_layer builds it"),
        reads("mission", "mission", of=MissionContext, doc="the mission, whose fence zones legs go around",
              optional=True),
    )

    @property
    def planning(self) -> RoutePlanning | None:
        """The worker planning the route while this leaf is RUNNING, else None."""
        return self._planning

    def initialise(self) -> None:
        self._planning: RoutePlanning | None = None
        self._count = 0

    def update(self) -> Status:
        if self._planning is None:
            return self._start()
        if not self._planning.done():
            return Status.RUNNING
        planning, self._planning = self._planning, None
        try:
            ordered, route = planning.result()
        except ValueError as exc:  # the mission's own problem: its reason
            self.feedback_message = str(exc)
            return Status.FAILURE
        except RuntimeError as exc:
            log.error("route planning failed: %s", exc)
            self.feedback_message = f"route planning failed: {str(exc).splitlines()[0]}"
            return Status.FAILURE
        self.bb.pois = ordered
        self.bb.route = route
        about = (f"{counted(self._count, 'PoI')}, {route.length_m:.0f} m ({route.method}), about "
                 f"{route.flight_time_s / 60:.1f} min and {route.battery_needed_pct or 0:.0f} % of the pack")
        charge = self.telemetry.battery_remaining_pct
        if self.optional("in_flight"):
            self.feedback_message = f"{about}; in flight already: the battery is not checked"
            return Status.SUCCESS
        if charge is None:
            log.warning("battery charge not reported: the route's %.0f %% could not be checked",
                        route.battery_needed_pct or 0)
            self.feedback_message = f"{about}; battery charge unknown"
            return Status.SUCCESS
        short = battery_shortfall(route, charge, self.p.battery_reserve_pct)
        if short:
            self.feedback_message = short + far_pois_hint(ordered, self._start_point)
            return Status.FAILURE
        self.feedback_message = f"{about}; battery {charge:.0f} %"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if self._planning is not None:  # halted while planning (an emergency took over)
            self._planning.cancel()
            self._planning = None

    def _start(self) -> Status:
        t = self.telemetry
        start = take_off_point(t)
        if start is None:
            self.feedback_message = "no home or position yet: no take-off point to plan from"
            return Status.FAILURE
        pois = list(self.bb.pois)
        if not pois:
            self.feedback_message = "no PoIs to plan a route over"
            return Status.FAILURE
        params = RouteParameters.from_ports(vars(self.p))
        context = self.optional("mission")
        fence: Geofence = context.geofence if context is not None else Geofence()
        outside = takeoff_problem(start, fence, t.home or start) or first_problem(
            pois, Limits.of(fence, params.altitude_m, params.max_distance_m), start)
        if outside:
            self.feedback_message = outside
            return Status.FAILURE
        self._count = len(pois)
        self._start_point = start
        keep = self.optional("file_mission") is not None or bool(self.optional("in_order"))
        zones = fence.shapes
        rally = [(r.lat, r.lon) for r in context.geofence.rally] if context is not None else []
        self._planning = RoutePlanning(pois, start, params, keep_order=keep, zones=zones, home=t.home or start,
                                       landings=rally)
        self.feedback_message = f"planning a route over {counted(len(pois), 'PoI')}"
        return Status.RUNNING

