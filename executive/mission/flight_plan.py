"""The items a mission would upload, planned without a vehicle: PoIs read, route planned, mission built.

The tree does the same in steps (ReadPOIs, PlanRoute, BuildMission); this is
the one function ``bt-exec plan`` and ``bt-exec upload`` use, built from the
same pure parts, so what they show is what a flight sends.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from executive.autopilots.identity import Autopilot
from executive.mission.builder import BuildParameters, build_mission, mission_from_file
from executive.mission.fence import FenceShape, Geofence
from executive.mission.files import MissionDocument, SourceItem
from executive.mission.limits import Limits, first_problem, takeoff_problem
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.route.solver import RoutePlan
from executive.mission.types import MissionPlan, Poi, PoiUse


@dataclass(frozen=True)
class FlightPlan:
    plan: MissionPlan
    pois: tuple[Poi, ...]  # in flight order
    route: RoutePlan | None  # None: the tree plans no route (or the file is flown as it is)
    roles: tuple[str, ...]  # what each seq is: "home", "take-off", "PoI 3", "photo", "end", or a file's line

    def item_rows(self) -> list[tuple[int, str, SourceItem]]:
        return [(seq, role, SourceItem.from_mission_item(item))
                for seq, (role, item) in enumerate(zip(self.roles, self.plan.items))]


def plan_flight(document: MissionDocument, use: PoiUse, build: BuildParameters, route: RouteParameters | None,
                autopilot: Autopilot | None, start: tuple[float, float] | None, home: tuple[float, float] | None = None,
                zones: Sequence[FenceShape] = (), landings: Sequence[tuple[float, float]] = ()) -> FlightPlan:
    """Raises ValueError (a PoI beyond the geofence, nothing to fly) with the reason.

    ``start`` is the take-off point; None where it is not known yet (no GPS):
    the take-off is then at 0/0 ("here" to the autopilot), the route is
    planned from the first PoI, and the geofence is left to the flight.
    """
    if use == PoiUse.MISSION and document.is_mission:
        plan = mission_from_file(document, autopilot)
        file_roles = (("home",) if plan.home_slot else ()) + tuple(it.where for it in document.items or ())
        ordered, route_plan = list(document.pois), None
        if route is not None and ordered:
            ordered, route_plan = plan_pois(ordered, start or (ordered[0].lat, ordered[0].lon), route,
                                            keep_order=True)
        assert len(file_roles) == len(plan.items)
        return FlightPlan(plan, tuple(ordered), route_plan, file_roles)
    pois = list(document.pois)
    if not pois:
        raise ValueError(f"{document.path or 'pois'}: no PoIs")
    route_plan = None
    if route is not None:
        fence_centre = home or start
        fence = Geofence(tuple(zones))
        outside = (takeoff_problem(start, fence, fence_centre) if start is not None else None) or first_problem(
            pois, Limits(route.altitude_m, None, route.max_distance_m or None, fence), fence_centre)
        if outside:
            raise ValueError(outside)
        pois, route_plan = plan_pois(pois, start or (pois[0].lat, pois[0].lon), route, keep_order=document.ordered,
                                     zones=zones if start is not None else (), home=home or start,
                                     landings=landings)
    plan = build_mission(pois, build, autopilot, start, home, route_plan.detours if route_plan is not None else ())
    roles: list[str] = ["home"] if plan.home_slot else []
    roles.append("take-off")
    numbers = {seq: n for n, seq in enumerate(plan.poi_seqs)}
    for seq in range(len(roles), len(plan.items)):
        if seq in numbers:
            poi = pois[numbers[seq]]
            roles.append(poi.label(numbers[seq] + 1) + (f": {poi.where}" if poi.where else ""))
        elif seq == plan.end_seq:
            roles.append("end")
        elif seq in plan.transit_seqs:
            roles.append("on the transit layer")
        elif seq in plan.detour_seqs:
            roles.append("detour around a fence zone")
        else:
            roles.append("photo")
    return FlightPlan(plan, tuple(pois), route_plan, tuple(roles))
