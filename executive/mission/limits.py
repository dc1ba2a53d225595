"""Where a PoI may be flown: the mission's limits, one set of rules for a PoI wherever it comes from (a PoI or
mission file at load, PlanRoute before the upload, the onboard API or a fleet coordinator in flight).

The limits are the mission's own: the altitude it flies where a PoI gives none, the geofence's ceiling
(``max_altitude_m`` above home) and radius (``max_distance_m`` from home), and its zones (inside every
inclusion zone, outside every exclusion zone). Each rule gives the reason as ``bt-exec check`` says it, or None.
Pure arithmetic on a sphere (executive.mission.fence): no shapely, so that a refusal never waits on a worker.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import NamedTuple

from executive.mission.fence import FenceShape, Geofence
from executive.mission.geodesy import distance_m, swapped_hint
from executive.mission.types import Poi

MIN_ALTITUDE_M = 1.0
LANDING_LABELS = ("NAV_LAND", "NAV_VTOL_LAND")  # a mission file's landing item is below any minimum by design


class Limits(NamedTuple):  # one compiled method at import, where a frozen dataclass has six
    altitude_m: float | None = None  # flown where a PoI gives none
    max_altitude_m: float | None = None  # geofence ceiling above home
    max_distance_m: float | None = None  # geofence radius from home
    fence: Geofence | None = None  # the mission's zones (inclusion and exclusion) and rally points

    @classmethod
    def of(cls, fence: Geofence, altitude_m: float | None = None, max_distance_m: float | None = None) -> Limits:
        """The limits a mission's one Geofence holds (its 0s are "off"), with the altitude it flies; its radius
        the nearer of the fence's and ``max_distance_m`` (a route planner's own, 0 or None: off)."""
        radii = [r for r in (fence.max_distance_m, max_distance_m) if r]
        return cls(altitude_m, fence.max_altitude_m or None, min(radii) if radii else None, fence)


class Point(NamedTuple):  # one compiled method at import, where a frozen dataclass has six
    """A place to fly to, as the rules see it: ``alt`` above home where known, a label for the messages."""

    lat: float
    lon: float
    alt: float | None
    label: str  # "PoI 3 'tower'", "rally point 1", a mission item's command
    where: str = ""  # file:line (or "api") it came from

    @classmethod
    def of_poi(cls, poi: Poi, number: int, limits: Limits) -> Point:
        alt = poi.alt if poi.alt is not None else limits.altitude_m
        return cls(poi.lat, poi.lon, alt, poi.label(number), poi.where)


def altitude_problem(p: Point, limits: Limits) -> str | None:
    """Above the ceiling, or (a PoI) below the lowest altitude flown."""
    if p.alt is None or p.label in LANDING_LABELS:
        return None
    if limits.max_altitude_m is not None and p.alt > limits.max_altitude_m:
        return (f"{p.label}: altitude {p.alt:g} m is above the geofence ceiling max_altitude_m "
                f"{limits.max_altitude_m:g} m")
    if p.alt < MIN_ALTITUDE_M and p.label.startswith("PoI"):
        return f"{p.label}: altitude {p.alt:g} m must be at least {MIN_ALTITUDE_M:g} m above home"
    return None


def distance_problem(p: Point, limits: Limits, home: tuple[float, float] | None, home_where: str = "") -> str | None:
    """Farther from ``home`` than ``max_distance_m`` (None where either is not known)."""
    radius = limits.max_distance_m
    if not radius or home is None:
        return None
    d = distance_m(*home, p.lat, p.lon)
    if d <= radius:
        return None
    at = f" ({home_where})" if home_where else ""
    return (f"{p.label} at {p.lat:.7f}, {p.lon:.7f} is {d:.0f} m from home{at}, beyond max_distance_m {radius:g} m"
            + swapped_hint(p.lat, p.lon, *home))


def zone_broken(lat: float, lon: float, fence: Geofence | None,
                home: tuple[float, float] | None) -> tuple[FenceShape, str] | None:
    """The first zone (lat, lon) is on the wrong side of, and "inside the exclusion circle of 50 m at FILE:LINE"
    (or "outside the inclusion ..."), or None."""
    for shape in fence.shapes if fence is not None else ():
        inside = shape.contains(lat, lon, home)
        if inside is None or inside == shape.inclusion:
            continue
        zone = f"the {shape.label}" + (f" at {shape.where}" if shape.where else "")
        return shape, (f"outside {zone}" if shape.inclusion else f"inside {zone}")
    return None


def zone_problem(p: Point, limits: Limits, home: tuple[float, float] | None) -> str | None:
    """Outside an inclusion zone or inside an exclusion zone."""
    broken = zone_broken(p.lat, p.lon, limits.fence, home)
    return f"{p.label} at {p.lat:.7f}, {p.lon:.7f} is {broken[1]}" if broken else None


def poi_problems(poi: Poi, number: int, limits: Limits, home: tuple[float, float] | None,
                 home_where: str = "") -> list[str]:
    """Every reason PoI ``number`` (1-based, as the messages count it) cannot be flown under ``limits`` from
    ``home``: ceiling and lowest altitude, distance from home, zones. Empty: it may be flown."""
    p = Point.of_poi(poi, number, limits)
    return [r for r in (altitude_problem(p, limits), distance_problem(p, limits, home, home_where),
                        zone_problem(p, limits, home)) if r]


def takeoff_problem(point: tuple[float, float], fence: Geofence | None,
                    home: tuple[float, float] | None = None) -> str | None:
    """Why no flight can start at ``point``: inside an exclusion zone, or outside an inclusion zone."""
    broken = zone_broken(*point, fence, home or point)
    return f"the take-off point is {broken[1]} ({point[0]:.7f}, {point[1]:.7f})" if broken else None


def first_problem(pois: Sequence[Poi], limits: Limits, home: tuple[float, float] | None,
                  numbers: Sequence[int] | None = None, located: bool = True) -> str | None:
    """The first reason any of ``pois`` cannot be flown (:func:`poi_problems`), after the file:line it came from
    where ``located``; ``numbers`` are the PoIs' own (default 1, 2, ...)."""
    for n, poi in zip(numbers if numbers is not None else itertools.count(1), pois):
        for reason in poi_problems(poi, n, limits, home):
            return f"{poi.where}: {reason}" if located and poi.where else reason
    return None
