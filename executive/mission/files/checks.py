"""A file's PoIs or items held to the mission's limits, before anything is sent.

The limits are the mission's own parameters: the altitude it flies, and the
geofence's ceiling and radius. Home, where a file gives it (a WPL home row, a
plan's plannedHomePosition), is where distances are measured from; where it
does not, points that no single home could keep inside the radius are refused
here, and each point is held to the vehicle's real home in flight (PlanRoute).
"""

from __future__ import annotations

import itertools

from executive.mission.files.document import (
    ABSOLUTE_FRAMES,
    RELATIVE_FRAMES,
    MissionDocument,
    SourceItem,
)
from executive.mission.geodesy import distance_m, swapped_hint
from executive.mission.limits import (
    Limits,
    Point,
    altitude_problem,
    distance_problem,
    zone_problem,
)
from executive.mission.types import PoiUse
from executive.schema.yaml_source import SchemaError

__all__ = ["Limits", "check_document"]


def check_document(doc: MissionDocument, use: PoiUse, limits: Limits) -> tuple[list[SchemaError], list[str]]:
    """(errors, notes) for flying ``doc`` with ``use`` (pois | mission) under ``limits``."""
    where = str(doc.path) if doc.path is not None else "pois"
    notes = list(doc.notes) + (list(doc.poi_notes) if use == PoiUse.POIS else [])
    too_many = _count_problem(doc, use, where)
    if too_many is not None:  # before any work that grows with the count
        return [too_many], notes
    if use == PoiUse.MISSION:
        if not doc.is_mission:
            return [SchemaError(where, f"use: mission needs a mission file (QGC WPL or .plan); this is {doc.format}, "
                                       f"which holds PoIs only (use: pois)")], notes
        if not doc.items:
            extra = f" only a fence ({len(doc.fence)} shapes)" if doc.fence else " no items"
            return [SchemaError(where, f"no mission items to upload: the file holds{extra}")], notes
        points = [_item_point(it, doc.home) for it in doc.items if it.located and not it.here]
    else:
        if not doc.pois:
            what = ("no waypoints with a position to take as PoIs (use: mission flies the file's own items)"
                    if doc.is_mission else "no PoIs")
            if doc.is_mission and doc.fence and not doc.items:
                what = f"no mission items, only a fence ({len(doc.fence)} shapes): not a mission or PoI file"
            return [SchemaError(where, what)], notes
        points = [Point.of_poi(p, n, limits) for n, p in enumerate(doc.pois, start=1)]
    errors = _altitudes(points, limits) + _distances(points, doc, limits) + _zones(points, doc, limits)
    return errors, notes


def _count_problem(doc: MissionDocument, use: PoiUse, where: str) -> SchemaError | None:
    from executive.autopilots.capacity import MISSION_COUNT_MAX
    from executive.mission.route import MAX_POIS
    if use == PoiUse.MISSION and doc.is_mission:
        count = len(doc.items or ()) + 1  # and home
        if count > MISSION_COUNT_MAX:
            return SchemaError(where, f"{count} mission items with home: more than MISSION_COUNT can carry "
                                      f"({MISSION_COUNT_MAX}); split the mission")
        return None
    if len(doc.pois) > MAX_POIS:
        return SchemaError(where, f"{len(doc.pois)} PoIs: more than bt-exec plans a route over (at most "
                                  f"{MAX_POIS}, and PX4 1.17 stores 10000 items, ArduCopter 4.1 SITL 650); "
                                  f"split them into missions of at most {MAX_POIS}")
    return None


def _item_point(item: SourceItem, home: SourceItem | None) -> Point:
    alt: float | None = None
    if item.frame in RELATIVE_FRAMES:
        alt = item.alt
    elif item.frame in ABSOLUTE_FRAMES and home is not None and home.alt:
        alt = item.alt - home.alt
    return Point(item.lat, item.lon, alt, item.name, item.where)


def _altitudes(points: list[Point], limits: Limits) -> list[SchemaError]:
    return [SchemaError(p.where or "pois", r) for p in points if (r := altitude_problem(p, limits))]


def _zones(points: list[Point], doc: MissionDocument, limits: Limits) -> list[SchemaError]:
    """Every point, and every rally point, inside each inclusion zone and outside each exclusion zone."""
    fence = limits.fence
    if fence is None or not fence.shapes:
        return []
    home = doc.home_position
    rally = [Point(r.lat, r.lon, r.alt_m, f"rally point {n}", r.where) for n, r in enumerate(fence.rally, start=1)]
    return [SchemaError(p.where or "pois", r) for p in points + rally if (r := zone_problem(p, limits, home))]


def _distances(points: list[Point], doc: MissionDocument, limits: Limits) -> list[SchemaError]:
    radius = limits.max_distance_m
    if not radius or not points:
        return []
    home = doc.home_position
    if home is not None:
        assert doc.home is not None
        return [SchemaError(p.where or "pois", r) for p in points
                if (r := distance_problem(p, limits, home, doc.home.where))]
    # No home in the file: two points farther apart than the fence's diameter cannot both be inside it.
    if len(points) > 400:  # the pairwise check is quadratic; the flight-time check still holds every point
        return []
    a, b, d = max(((a, b, distance_m(a.lat, a.lon, b.lat, b.lon)) for a, b in itertools.combinations(points, 2)),
                  key=lambda t: t[2], default=(None, None, 0.0))
    if a is not None and b is not None and d > 2 * radius:
        hint = swapped_hint(b.lat, b.lon, a.lat, a.lon) or swapped_hint(a.lat, a.lon, b.lat, b.lon)
        return [SchemaError(b.where or "pois", f"{b.label} is {d:.0f} m from {a.label} ({a.where}): no home "
                                               f"keeps both within max_distance_m {radius:g} m" + hint)]
    return []
