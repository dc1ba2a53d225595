"""A lawn-mower grid over a polygon, as QGroundControl's Survey lays it out (SurveyComplexItem).

The polygon goes onto a plane tangent at its first vertex (QGC's
convertGeoToNed: an azimuthal equidistant projection on a sphere of 6,371 km).
Parallel lines ``spacing_m`` apart, at ``angle_deg`` from north, are laid
across its bounding box (QGC's: from the box's centre, over its larger side
plus 2 km, the first one at the far edge of that span) and each is cut by the
polygon: a transect runs between the two cuts farthest apart (over any concave notch between them, which
:func:`lay` measures). All transects
point the way the first does; the entry corner reverses their order and their
direction; every other one is reversed (the lawn mower); and each is extended
by ``turnaround_m`` at both ends. With ``hover_every_m`` the points to stop and
photograph along each transect are added (QGC's hover and capture).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from itertools import pairwise

NED_RADIUS_M = 6_371_000.0  # QGC's convertGeoToNed (CONSTANTS_RADIUS_OF_EARTH)
QT_RADIUS_M = 6_371_007.2  # QGeoCoordinate's atDistanceAndAzimuth, distanceTo, azimuthTo
SPAN_MARGIN_M = 2000.0  # QGC: the lines outrun the bounding box by this, so that any angle crosses it


class Entry(StrEnum):
    """QGC's entry location (``entryLocation`` 0-3 in a .plan)."""

    TOP_LEFT = "top_left"
    TOP_RIGHT = "top_right"
    BOTTOM_LEFT = "bottom_left"
    BOTTOM_RIGHT = "bottom_right"

    @classmethod
    def from_qgc(cls, number: int) -> Entry:
        return list(cls)[number]


class Kind(StrEnum):
    TURNAROUND = "turnaround"
    ENTRY = "entry"
    HOVER = "hover"
    EXIT = "exit"


@dataclass(frozen=True)
class GridPoint:
    lat: float
    lon: float
    kind: Kind
    transect: int  # from 1


def to_plane(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    """(east, north) in metres of (lat, lon) on the plane tangent at (lat0, lon0)."""
    p, p0 = math.radians(lat), math.radians(lat0)
    dl = math.radians(lon - lon0)
    cos_c = math.sin(p0) * math.sin(p) + math.cos(p0) * math.cos(p) * math.cos(dl)
    c = math.acos(max(-1.0, min(1.0, cos_c)))
    k = 1.0 if c == 0.0 else c / math.sin(c)
    north = k * (math.cos(p0) * math.sin(p) - math.sin(p0) * math.cos(p) * math.cos(dl)) * NED_RADIUS_M
    east = k * math.cos(p) * math.sin(dl) * NED_RADIUS_M
    return east, north


def from_plane(east: float, north: float, lat0: float, lon0: float) -> tuple[float, float]:
    x, y = north / NED_RADIUS_M, east / NED_RADIUS_M
    c = math.hypot(x, y)
    p0, l0 = math.radians(lat0), math.radians(lon0)
    if c == 0.0:
        return lat0, lon0
    lat = math.asin(math.cos(c) * math.sin(p0) + x * math.sin(c) * math.cos(p0) / c)
    lon = l0 + math.atan2(y * math.sin(c), c * math.cos(p0) * math.cos(c) - x * math.sin(p0) * math.sin(c))
    return math.degrees(lat), math.degrees(lon)


def azimuth_deg(a: tuple[float, float], b: tuple[float, float]) -> float:
    p1, p2 = math.radians(a[0]), math.radians(b[0])
    dl = math.radians(b[1] - a[1])
    y = math.sin(dl) * math.cos(p2)
    x = math.cos(p1) * math.sin(p2) - math.sin(p1) * math.cos(p2) * math.cos(dl)
    return (math.degrees(math.atan2(y, x)) + 360.0) % 360.0


def sphere_distance_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    p1, p2 = math.radians(a[0]), math.radians(b[0])
    dp, dl = p2 - p1, math.radians(b[1] - a[1])
    h = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * QT_RADIUS_M * math.asin(min(1.0, math.sqrt(h)))


def at_distance(a: tuple[float, float], distance_m: float, azimuth: float) -> tuple[float, float]:
    """The point ``distance_m`` from ``a`` along ``azimuth`` (negative: behind it), on QGeoCoordinate's sphere."""
    d = distance_m / QT_RADIUS_M
    p1, l1, t = math.radians(a[0]), math.radians(a[1]), math.radians(azimuth)
    p2 = math.asin(math.sin(p1) * math.cos(d) + math.cos(p1) * math.sin(d) * math.cos(t))
    l2 = l1 + math.atan2(math.sin(t) * math.sin(d) * math.cos(p1), math.cos(d) - math.sin(p1) * math.sin(p2))
    return math.degrees(p2), (math.degrees(l2) + 540.0) % 360.0 - 180.0


Point = tuple[float, float]  # (east, north) on the plane
Line = tuple[Point, Point]


def _rotate(point: Point, origin: Point, angle_deg: float) -> Point:
    r = math.radians(-angle_deg)
    dx, dy = point[0] - origin[0], point[1] - origin[1]
    return (dx * math.cos(r) - dy * math.sin(r) + origin[0], dx * math.sin(r) + dy * math.cos(r) + origin[1])


def _crossing(a: Line, b: Line) -> Point | None:
    """Where segments a and b cross, ends included (QLineF's BoundedIntersection), or None."""
    (x1, y1), (x2, y2) = a
    (x3, y3), (x4, y4) = b
    den = (x1 - x2) * (y3 - y4) - (y1 - y2) * (x3 - x4)
    if den == 0.0:
        return None
    t = ((x1 - x3) * (y3 - y4) - (y1 - y3) * (x3 - x4)) / den
    u = ((x1 - x3) * (y1 - y2) - (y1 - y3) * (x1 - x2)) / den
    if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
        return (x1 + t * (x2 - x1), y1 + t * (y2 - y1))
    return None


def _cut(lines: list[Line], ring: list[Point]) -> list[tuple[Line, float]]:
    """Each line that crosses the ring, cut to its two crossings farthest apart, and how much of it between them
    lies outside the ring (a concave notch it spans; 0 for a convex area)."""
    out = []
    edges = list(pairwise(ring))
    for line in lines:
        cuts: list[Point] = []
        for edge in edges:
            p = _crossing(line, edge)
            if p is not None and p not in cuts:
                cuts.append(p)
        if len(cuts) > 1:  # the two farthest apart, the first such pair in QGC's order
            best, pair = 0.0, (cuts[0], cuts[1])
            for a in cuts:
                for b in cuts:
                    d = math.dist(a, b)
                    if d > best:
                        best, pair = d, (a, b)
            out.append((pair, _outside_m(pair, cuts, ring)))
    return out


def _outside_m(pair: Line, cuts: list[Point], ring: list[Point]) -> float:
    """How much of ``pair`` lies outside ``ring``: the stretches between its crossings whose middle is outside."""
    along = sorted(math.dist(pair[0], c) for c in cuts)
    (x0, y0), (x1, y1) = pair
    length = math.dist(pair[0], pair[1]) or 1.0
    outside = 0.0
    for a, b in pairwise(along):
        t = (a + b) / 2 / length
        if b - a > 1e-6 and not _inside((x0 + t * (x1 - x0), y0 + t * (y1 - y0)), ring):
            outside += b - a
    return outside


def _inside(p: Point, ring: list[Point]) -> bool:
    inside = False
    for (x1, y1), (x2, y2) in pairwise(ring):
        if (y1 > p[1]) != (y2 > p[1]) and p[0] < x1 + (p[1] - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def _qt_angle(line: Line) -> float:
    (x1, y1), (x2, y2) = line
    return math.degrees(math.atan2(-(y2 - y1), x2 - x1)) % 360.0  # QLineF::angle, its y axis pointing down


def transects(polygon: list[tuple[float, float]], spacing_m: float, angle_deg: float,
              entry: Entry = Entry.TOP_LEFT, turnaround_m: float = 0.0,
              hover_every_m: float | None = None) -> list[list[GridPoint]]:
    """The grid over ``polygon`` ((lat, lon) vertices, 3 or more), transect by transect, in flight order."""
    return lay(polygon, spacing_m, angle_deg, entry, turnaround_m, hover_every_m)[0]


def _clamped(angle_deg: float) -> float:
    """QGC clamps the angle to -90..90 so that the transects keep their order."""
    if angle_deg > 90.0:
        return angle_deg - 180.0
    if angle_deg < -90.0:
        return angle_deg + 180.0
    return angle_deg


def line_offset_m(polygon: Sequence[tuple[float, float]], angle_deg: float, point: tuple[float, float]) -> float:
    """How far across the transects ``point`` (lat, lon) is from the polygon's first vertex: :func:`lay`'s
    ``offset_m`` that lays a transect through it."""
    lat0, lon0 = polygon[0]
    return _rotate(to_plane(point[0], point[1], lat0, lon0), (0.0, 0.0), -_clamped(angle_deg))[0]


def lay(polygon: list[tuple[float, float]], spacing_m: float, angle_deg: float,
        entry: Entry = Entry.TOP_LEFT, turnaround_m: float = 0.0,
        hover_every_m: float | None = None, offset_m: float | None = None) -> tuple[list[list[GridPoint]], list[float]]:
    """:func:`transects`, and for each (in flight order) the metres of it outside the polygon: a transect of a
    concave area runs between its two farthest crossings, over any notch between them. ``offset_m``: the lines
    laid ``offset_m`` across from the polygon's first vertex and every ``spacing_m`` from there (a fleet's band,
    on the whole area's lines), not from the bounding box's edge as QGC lays them."""
    if len(polygon) < 3:
        raise ValueError("a survey area needs at least 3 vertices")
    lat0, lon0 = polygon[0]
    ring = [(0.0, 0.0)] + [to_plane(lat, lon, lat0, lon0) for lat, lon in polygon[1:]]
    ring.append(ring[0])
    xs, ys = [p[0] for p in ring], [p[1] for p in ring]
    centre = ((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2)
    angle = _clamped(angle_deg)
    span = max(max(xs) - min(xs), max(ys) - min(ys)) + SPAN_MARGIN_M
    half = span / 2
    lines: list[Line] = []
    x = centre[0] - half
    if offset_m is not None:  # the first vertex, unrotated about the centre, is at x = through - offset_m
        through = _rotate((0.0, 0.0), centre, -angle)[0] + offset_m
        x += (through - x) % spacing_m
    while x < centre[0] + half:
        lines.append((_rotate((x, centre[1] - half), centre, angle), _rotate((x, centre[1] + half), centre, angle)))
        x += spacing_m
    cut = _cut(lines, ring)
    if len(cut) < 2 and not (offset_m is not None and cut):  # fewer than two: one through the centre
        (ax, ay), (bx, by) = lines[0]
        shift = (centre[0] - (ax + bx) / 2, centre[1] - (ay + by) / 2)
        cut = _cut([((ax + shift[0], ay + shift[1]), (bx + shift[0], by + shift[1]))], ring)
    if not cut:
        raise ValueError("the survey area is too small or not a polygon: no transect crosses it")
    outside = [o for _, o in cut]
    first = _qt_angle(cut[0][0])
    aligned = [line if abs(_qt_angle(line) - first) <= 1.0 else (line[1], line[0]) for line, _ in cut]
    geo = [[from_plane(*line[0], lat0, lon0), from_plane(*line[1], lat0, lon0)] for line in aligned]
    if entry in (Entry.BOTTOM_LEFT, Entry.BOTTOM_RIGHT):
        geo = [t[::-1] for t in geo]
    if entry in (Entry.TOP_RIGHT, Entry.BOTTOM_RIGHT):
        geo, outside = geo[::-1], outside[::-1]
    geo = [t[::-1] if i % 2 else t for i, t in enumerate(geo)]  # the lawn mower
    out = []
    for number, (start, end) in enumerate(geo, start=1):
        points = [GridPoint(*start, Kind.ENTRY, number)]
        heading = azimuth_deg(start, end)
        if hover_every_m:
            length = sphere_distance_m(start, end)
            if hover_every_m < length:
                points += [GridPoint(*at_distance(start, hover_every_m * (i + 1), heading), Kind.HOVER, number)
                           for i in range(math.floor(length / hover_every_m))]
        points.append(GridPoint(*end, Kind.EXIT, number))
        if turnaround_m > 0:
            before = at_distance(start, -turnaround_m, heading)
            after = at_distance(end, -turnaround_m, azimuth_deg(end, (points[-2].lat, points[-2].lon)))
            points = [GridPoint(*before, Kind.TURNAROUND, number), *points, GridPoint(*after, Kind.TURNAROUND, number)]
        out.append(points)
    return out, outside
