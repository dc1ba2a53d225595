"""What a mission (or a PoI or mission file) would upload, planned and built by the same parts as its tree's."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import TYPE_CHECKING, Any

from executive.autopilots.identity import Autopilot
from executive.flight.mission_file import Mission
from executive.mavlink.mission_items import MissionItem
from executive.mission.builder import BuildParameters
from executive.schema.yaml_source import Problems
from executive.tree.registry import LeafRole

if TYPE_CHECKING:  # the link's vehicle loads only for the commands that connect; the route's code for a plan
    from executive.mavlink.snapshot import Snapshot
    from executive.mission.route.estimate import RouteParameters
    from executive.vehicle.mavlink_vehicle import Vehicle

log = logging.getLogger("bt_exec")


def build_params(mission: Mission) -> BuildParameters | None:
    """The mission builder's parameters, as the mission's tree gives them to its leaf that builds the mission."""
    params = mission.parameters_of(LeafRole.BUILD_MISSION)
    return BuildParameters.from_ports(params) if params is not None else None


def route_params(mission: Mission) -> RouteParameters | None:
    """The route planner's parameters, as the mission's tree gives them to its leaf that plans the route."""
    from executive.mission.route.estimate import RouteParameters
    params = mission.parameters_of(LeafRole.PLAN_ROUTE)
    return RouteParameters.from_ports(params) if params is not None else None


def mission_flight(mission: Mission, autopilot: Autopilot | None, start: tuple[float, float] | None,
                    home: tuple[float, float] | None) -> Any:
    """What the mission's tree would upload, from this take-off point (raises ValueError)."""
    from executive.mission.builder import BuildParameters
    from executive.mission.flight_plan import plan_flight
    assert mission.document is not None
    build = build_params(mission) or BuildParameters(altitude_m=30.0)
    landings = [(r.lat, r.lon) for r in mission.geofence.rally]
    return plan_flight(mission.document, mission.pois.use, build, route_params(mission), autopilot, start, home,
                       zones=mission.geofence.shapes, landings=landings)


def upload_document(path: Path, args: argparse.Namespace) -> Any:
    """A PoI or mission file to upload, read and its ``--use`` settled (raises Problems)."""
    from executive.mission.files import read_mission_file
    from executive.schema.yaml_source import SchemaError
    document = read_mission_file(path, args.format)
    from executive.mission.types import PoiUse
    args.use = PoiUse(args.use or (PoiUse.MISSION if document.is_mission else PoiUse.POIS))
    if args.use == PoiUse.MISSION and not document.is_mission:
        raise Problems([SchemaError(f"{path}", f"--use mission needs a mission file (QGC WPL or .plan); "
                                               f"this is {document.format}")])
    return document


def planned_from_here(source: Any, args: argparse.Namespace) -> bool:
    """Whether an upload plans its mission from the vehicle's home (PoIs to fly), not a mission file's own items."""
    from executive.mission.types import PoiUse
    if isinstance(source, Mission):
        document = source.document
        return not (source.pois.use == PoiUse.MISSION and document is not None and document.is_mission)
    return not (args.use == PoiUse.MISSION and source.is_mission)


def items_for(source: Any, vehicle: Vehicle, snapshot: Snapshot, args: argparse.Namespace) -> list[MissionItem]:
    """The mission items a mission (or a file read by upload_document) stands for, planned and built by the
    same pure parts as the tree's, and held to the flight's checks: every PoI within the tree's
    ``max_distance_m`` of home, and the route within the battery's charge less its reserve (raises ValueError).
    A PoI file is flown in its order, checked with PlanRoute's defaults."""
    import dataclasses

    from executive.mission.builder import BuildParameters
    from executive.mission.flight_plan import plan_flight
    from executive.mission.route.estimate import RouteParameters, battery_shortfall, far_pois_hint
    from executive.vehicle.readiness import take_off_point
    t = snapshot
    start = take_off_point(t)
    planned = planned_from_here(source, args)
    if start is None and planned:
        log.warning("the autopilot has no home or position yet: the take-off is at 0/0 (\"here\"), the route is "
                    "planned from the first PoI, and no PoI was held to the geofence")
    if isinstance(source, Mission):
        flight, route = mission_flight(source, vehicle.autopilot, start, t.home), route_params(source)
    else:
        route = dataclasses.replace(RouteParameters(altitude_m=args.altitude), method="as-given") if planned else None
        flight = plan_flight(source, args.use, BuildParameters(altitude_m=args.altitude), route, vehicle.autopilot,
                             start, t.home)
    if planned and route is not None and flight.route is not None:
        charge = t.battery_remaining_pct
        if t.armed:
            log.info("the vehicle is armed: the route's %.0f %% of the pack is not held to its charge",
                     flight.route.battery_needed_pct or 0)
        elif charge is None:
            log.warning("battery charge not reported: the route's %.0f %% could not be checked",
                        flight.route.battery_needed_pct or 0)
        else:
            short = battery_shortfall(flight.route, charge, route.battery_reserve_pct)
            if short:
                raise ValueError(short + (far_pois_hint(flight.pois, start) if start else ""))
    return list(flight.plan.items)


def parse_home(text: str) -> tuple[tuple[float, float], float]:
    """``LAT,LON[,ALT]`` (``--home``) -> ((lat, lon), alt); raises ValueError naming the option."""
    from executive.mission.types import check_coordinate
    try:
        parts = [float(v) for v in text.split(",")]
        if len(parts) not in (2, 3):
            raise ValueError
    except ValueError:
        raise ValueError(f"--home {text!r}: expected LAT,LON[,ALT] (write --home=-30.07,-51.11 for a negative "
                         f"latitude)") from None
    problem = check_coordinate(parts[0], parts[1])
    if problem:
        raise ValueError(f"--home {text!r}: {problem}")
    return (parts[0], parts[1]), (parts[2] if len(parts) > 2 else 0.0)


def full_pack_note(mission: Mission, flight: Any, start: tuple[float, float]) -> str | None:
    """What to say of a planned route that even a full pack cannot fly with PlanRoute's reserve, or None."""
    from executive.mission.route.estimate import RouteParameters, battery_shortfall, far_pois_hint
    params = mission.parameters_of(LeafRole.PLAN_ROUTE)
    if flight.route is None or params is None:
        return None
    short = battery_shortfall(flight.route, 100.0, RouteParameters.from_ports(params).battery_reserve_pct)
    if not short:
        return None
    return (short.replace("not enough battery", "not enough battery on a full pack") + ": a flight refuses it"
            + far_pois_hint(flight.pois, start))
