"""What a mission (or a PoI or mission file) would upload, planned and built by the same parts as its tree's."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path
from typing import Any

from executive.autopilots.identity import Autopilot
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.telemetry import Snapshot
from executive.mission.builder import BuildParameters
from executive.mission.route.estimate import RouteParameters
from executive.schema.yaml_source import Problems
from executive.tree.loader.mission_file import Mission
from executive.tree.registry import LeafRole
from executive.vehicle.mavlink_vehicle import Vehicle

log = logging.getLogger("bt_exec")


def build_params(mission: Mission) -> BuildParameters | None:
    """The mission builder's parameters, as the mission's tree gives them to its leaf that builds the mission."""
    params = mission.parameters_of(LeafRole.BUILD_MISSION)
    return BuildParameters.from_ports(params) if params is not None else None


def route_params(mission: Mission) -> RouteParameters | None:
    """The route planner's parameters, as the mission's tree gives them to its leaf that plans the route."""
    params = mission.parameters_of(LeafRole.PLAN_ROUTE)
    return RouteParameters.from_ports(params) if params is not None else None


def mission_flight(mission: Mission, autopilot: Autopilot | None, start: tuple[float, float] | None,
                    home: tuple[float, float] | None) -> Any:
    """What the mission's tree would upload, from this take-off point (raises ValueError)."""
    from executive.mission.builder import BuildParameters
    from executive.mission.flight_plan import plan_flight
    assert mission.document is not None
    build = build_params(mission) or BuildParameters(altitude_m=30.0)
    return plan_flight(mission.document, mission.pois.use, build, route_params(mission), autopilot, start, home)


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


def items_for(source: Any, vehicle: Vehicle, snapshot: Snapshot, args: argparse.Namespace) -> list[MissionItem]:
    """The mission items a mission (or a file read by upload_document) stands for, planned and built by the
    same pure parts as the tree's."""
    from executive.mission.builder import BuildParameters
    from executive.mission.flight_plan import plan_flight
    t = snapshot
    here = (t.lat_deg, t.lon_deg) if t.lat_deg is not None and t.lon_deg is not None and (
        t.lat_deg, t.lon_deg) != (0.0, 0.0) else None
    start = t.home or here
    if start is None:
        log.warning("the autopilot has no home or position yet: the take-off is at 0/0 (\"here\"), the route is "
                    "planned from the first PoI, and no PoI was held to the geofence")
    if isinstance(source, Mission):
        return list(mission_flight(source, vehicle.autopilot, start, t.home).plan.items)
    flight = plan_flight(source, args.use, BuildParameters(altitude_m=args.altitude), None, vehicle.autopilot,
                         start, t.home)
    return list(flight.plan.items)
