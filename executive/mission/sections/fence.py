"""A mission's ``fence:``, ``rally:`` and ``autopilot_fence:``, checked with file:line, and the one Geofence they
make with the PoI file's own fence and rally points and the guard's ``max_distance_m`` / ``max_altitude_m``."""

from __future__ import annotations

import math
from typing import Any

from executive.mission.fence import AutopilotFence, FenceAction, FenceShape, Geofence, RallyPoint
from executive.mission.files.document import MissionDocument
from executive.mission.types import check_poi_position
from executive.schema.checker import Checker
from executive.schema.ports import Port, PortError
from executive.schema.yaml_source import Located

FENCE_KEYS = {
    "action": " | ".join(FenceAction) + " (default rtl): what the autopilot does on a breach",
    "zones": "a list of {inclusion: ZONE} or {exclusion: ZONE}, ZONE a polygon [[lat, lon], ...] "
             "or a circle {center: [lat, lon], radius_m: M}",
}
MAX_RADIUS_M = 1e6  # a fence of a few kilometres is flat enough for executive.mission.fence's local projection
ZONE_EXPECTED = ("expected {inclusion: ZONE} or {exclusion: ZONE}, ZONE a polygon [[lat, lon], [lat, lon], "
                 "[lat, lon], ...] or a circle {center: [lat, lon], radius_m: M}")
RALLY_EXPECTED = "expected [lat, lon, alt_m] or {lat, lon, alt_m} (alt_m above home)"
AUTOPILOT_FENCE_PORT = Port("autopilot_fence", str, AutopilotFence.ENABLE.value,
                            "what bt-exec may do to the autopilot's own fence", choices=tuple(AutopilotFence))
ACTION_PORT = Port("action", str, FenceAction.RTL.value, "what the autopilot does on a breach",
                   choices=tuple(FenceAction))


def parse_fence(node: Located | None, checker: Checker) -> tuple[tuple[FenceShape, ...], FenceAction]:
    if node is None:
        return (), FenceAction.RTL
    if not checker.mapping(node, "fence", FENCE_KEYS):
        return (), FenceAction.RTL
    action = FenceAction.RTL
    if "action" in node.value:
        try:
            action = FenceAction(ACTION_PORT.check(node.value["action"].value))
        except PortError as exc:
            checker.error(node.value["action"].loc, f"fence {exc}")
    zones = node.value.get("zones")
    if zones is None:
        return (), action
    if not zones.is_list:
        checker.error(zones.loc, f"fence zones must be a list: {ZONE_EXPECTED}")
        return (), action
    shapes = []
    for number, zone in enumerate(zones.value, start=1):
        shape = _zone(zone, number, checker)
        if shape is not None:
            shapes.append(shape)
    return tuple(shapes), action


def _zone(zone: Located, number: int, checker: Checker) -> FenceShape | None:
    if not (zone.is_map and len(zone.value) == 1 and set(zone.value) <= {"inclusion", "exclusion"}):
        checker.error(zone.loc, f"fence zone {number}: {ZONE_EXPECTED}")
        return None
    (role, body), = zone.value.items()
    inclusion = role == "inclusion"
    where = str(body.loc)
    if body.is_list:
        vertices = []
        for vertex in body.value:
            point = _latlon(vertex)
            if point is None:
                checker.error(vertex.loc, f"fence zone {number}: a vertex is [lat, lon] in degrees")
                return None
            vertices.append(point)
        if len(vertices) < 3:
            checker.error(body.loc, f"fence zone {number}: a polygon needs at least 3 vertices, not {len(vertices)}")
            return None
        return FenceShape(inclusion, tuple(vertices), where=where)
    if body.is_map and set(body.value) == {"center", "radius_m"}:
        center = _latlon(body.value["center"])
        radius = body.value["radius_m"].value
        if center is None:
            checker.error(body.value["center"].loc, f"fence zone {number}: center is [lat, lon] in degrees")
            return None
        if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not 0 < radius < MAX_RADIUS_M:
            given = f"{radius:g}" if isinstance(radius, (int, float)) and not isinstance(radius, bool) else repr(radius)
            checker.error(body.value["radius_m"].loc, f"fence zone {number}: radius_m must be metres above 0 and "
                                                      f"below {MAX_RADIUS_M:.0f} (1000 km), not {given}")
            return None
        return FenceShape(inclusion, center=center, radius_m=float(radius), where=where)
    checker.error(body.loc, f"fence zone {number}: {ZONE_EXPECTED}")
    return None


def _latlon(node: Located) -> tuple[float, float] | None:
    if not node.is_list or len(node.value) != 2:
        return None
    lat, lon = (v.value for v in node.value)
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in (lat, lon)):
        return None
    if check_poi_position(float(lat), float(lon)):
        return None
    return float(lat), float(lon)


def parse_rally(node: Located | None, checker: Checker) -> tuple[RallyPoint, ...]:
    if node is None:
        return ()
    if not node.is_list:
        checker.error(node.loc, f"rally must be a list: {RALLY_EXPECTED}")
        return ()
    points = []
    for number, entry in enumerate(node.value, start=1):
        values: list[Any] = []
        if entry.is_list and len(entry.value) == 3:
            values = [v.value for v in entry.value]
        elif entry.is_map and set(entry.value) == {"lat", "lon", "alt_m"}:
            values = [entry.value[k].value for k in ("lat", "lon", "alt_m")]
        if len(values) != 3 or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                                   for v in values) or check_poi_position(values[0], values[1]):
            checker.error(entry.loc, f"rally point {number}: {RALLY_EXPECTED}")
            continue
        if not 0 < values[2] <= 10000:
            checker.error(entry.loc, f"rally point {number}: alt_m is metres above home, above 0")
            continue
        points.append(RallyPoint(float(values[0]), float(values[1]), float(values[2]), where=str(entry.loc)))
    return tuple(points)


def geofence_of(shapes: tuple[FenceShape, ...], rally: tuple[RallyPoint, ...], action: FenceAction,
                document: MissionDocument | None, max_distance_m: float | None,
                max_altitude_m: float | None) -> Geofence:
    """The mission's one fence: its own zones and rally points, then the PoI file's, and the guard's limits."""
    file_shapes = document.fence if document is not None else ()
    file_rally = tuple(RallyPoint(r.lat, r.lon, r.alt, r.where) for r in (document.rally if document else ()))
    return Geofence(shapes + tuple(file_shapes), max_distance_m or 0.0, max_altitude_m or 0.0, rally + file_rally,
                    action)
