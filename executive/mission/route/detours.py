"""Legs around no-fly zones: the shortest way between two points that stays inside every inclusion zone and
outside every exclusion zone by ``margin_m``.

The zones are projected onto a plane around the take-off point (pyproj's azimuthal equidistant projection) and
grown (exclusion) or shrunk (inclusion) by the margin with shapely. A leg that is clear flies straight; one that
is not goes through the corners of the grown zones, which are the nodes of a visibility graph (two nodes are
joined where the straight line between them is clear), over the shortest path in it (Floyd–Warshall, numpy).
The nodes sit ``CLEARANCE_M`` beyond the margin, so that a path along a zone's corners never touches it. A
circle is grown as a polygon of ``4 * QUAD_SEGS`` corners whose edges stay outside the circle.

shapely, numpy and pyproj are imported here only, and this module only when a mission has zones.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from executive.mission.fence import FenceShape

DEFAULT_MARGIN_M = 5.0
CLEARANCE_M = 1.0
QUAD_SEGS = 4


@dataclass(frozen=True)
class Legs:
    """Distances (m) between every pair of the points asked for, and the corners each leg passes."""

    matrix: Any  # numpy array, inf where no clear way exists
    _next: Any
    _nodes_latlon: tuple[tuple[float, float], ...]
    points: int

    def corners(self, i: int, j: int) -> list[tuple[float, float]]:
        """(lat, lon) of the zone corners the shortest way from point ``i`` to point ``j`` turns at."""
        out = []
        k = int(self._next[i, j])
        while k >= 0 and k != j:
            out.append(self._nodes_latlon[k])
            k = int(self._next[k, j])
        return out


class Zones:
    """The mission's fence zones on a plane around ``origin``, grown and shrunk by ``margin_m``."""

    def __init__(self, shapes: Sequence[FenceShape], origin: tuple[float, float],
                 margin_m: float = DEFAULT_MARGIN_M, home: tuple[float, float] | None = None) -> None:
        import shapely
        from pyproj import Transformer
        self.margin_m = margin_m
        self._shapes, self._home = tuple(shapes), home or origin
        self._to_xy = Transformer.from_crs(
            "EPSG:4326", f"+proj=aeqd +lat_0={origin[0]} +lon_0={origin[1]} +datum=WGS84 +units=m", always_xy=True)
        self._to_latlon = Transformer.from_crs(self._to_xy.target_crs, "EPSG:4326", always_xy=True)
        keep_out, keep_in, corners = [], [], []
        for shape in shapes:
            area = self._area(shape, home)
            if area is None:
                continue
            if shape.inclusion:
                keep_in.append(area.buffer(-margin_m, quad_segs=QUAD_SEGS))
                ring = area.buffer(-(margin_m + CLEARANCE_M), quad_segs=QUAD_SEGS, join_style="mitre")
            else:
                keep_out.append(area.buffer(margin_m, quad_segs=QUAD_SEGS))
                ring = area.buffer(margin_m + CLEARANCE_M, quad_segs=QUAD_SEGS, join_style="mitre")
            for part in getattr(ring, "geoms", [ring]):
                if not part.is_empty:
                    corners.extend(part.exterior.coords[:-1])
        self.keep_out = shapely.union_all(keep_out) if keep_out else None
        self.keep_in = shapely.intersection_all(keep_in) if keep_in else None
        for geometry in (self.keep_out, self.keep_in):
            if geometry is not None:
                shapely.prepare(geometry)
        inside = [c for c in corners if self._clear_point(c)]
        self.corners: list[tuple[float, float]] = inside

    def _area(self, shape: FenceShape, home: tuple[float, float] | None) -> Any:
        from shapely.geometry import Point, Polygon
        if shape.kind == "circle":
            centre = home if shape.around_home else shape.center
            if centre is None:
                return None
            # A circle's polygon has its edges (not only its corners) outside the circle: radius / cos(pi/n).
            n = 4 * QUAD_SEGS
            return Point(self.xy(*centre)).buffer(shape.radius_m / math.cos(math.pi / n), quad_segs=QUAD_SEGS)
        return Polygon([self.xy(lat, lon) for lat, lon in shape.vertices]).buffer(0)

    def xy(self, lat: float, lon: float) -> tuple[float, float]:
        x, y = self._to_xy.transform(lon, lat)
        return float(x), float(y)

    def latlon(self, x: float, y: float) -> tuple[float, float]:
        lon, lat = self._to_latlon.transform(x, y)
        return float(lat), float(lon)

    def _clear_point(self, p: tuple[float, float]) -> bool:
        import shapely
        point = shapely.points(*p)
        if self.keep_out is not None and shapely.intersects(self.keep_out, point):
            return False
        return self.keep_in is None or bool(shapely.covered_by(point, self.keep_in))

    def clear(self, a: Any, b: Any) -> Any:
        """For each row of ``a`` and ``b`` ((k, 2) arrays of x, y): whether the straight leg between them is clear."""
        import numpy as np
        import shapely
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        ok = np.ones(len(a), dtype=bool)
        if self.keep_out is not None:
            ok &= ~shapely.intersects(self.keep_out, lines)
        if self.keep_in is not None:
            ok &= shapely.covered_by(lines, self.keep_in)
        return ok

    def legs(self, points: Sequence[tuple[float, float]]) -> Legs:
        """The shortest clear way between every pair of ``points`` (lat, lon)."""
        import numpy as np
        xy = np.array([self.xy(lat, lon) for lat, lon in points] + list(self.corners), dtype=float).reshape(-1, 2)
        n = len(xy)
        i, j = np.triu_indices(n, 1)
        ok = self.clear(xy[i], xy[j])
        w = np.full((n, n), np.inf)
        np.fill_diagonal(w, 0.0)
        length = np.hypot(*(xy[i] - xy[j]).T)
        w[i[ok], j[ok]] = length[ok]
        w[j[ok], i[ok]] = length[ok]
        nxt = np.where(np.isfinite(w), np.arange(n)[None, :], -1)
        for k in range(n):
            via = w[:, k:k + 1] + w[k:k + 1, :]
            better = via < w - 1e-9
            w = np.where(better, via, w)
            nxt = np.where(better, nxt[:, k:k + 1], nxt)
        corners = tuple(self.latlon(x, y) for x, y in xy)
        return Legs(w[:len(points), :len(points)], nxt, corners, len(points))

    def unreachable(self, points: Sequence[tuple[float, float]], labels: Sequence[str]) -> str | None:
        """Why a point cannot be flown to (on the wrong side of a zone, or within its margin), or None."""
        from executive.mission.fence import Geofence
        from executive.mission.limits import zone_broken
        for (lat, lon), label in zip(points, labels):
            if not self._clear_point(self.xy(lat, lon)):
                broken = zone_broken(lat, lon, Geofence(self._shapes), self._home)
                if broken:
                    return f"{label} at {lat:.7f}, {lon:.7f} is {broken[1]}"
                return (f"{label} at {lat:.7f}, {lon:.7f} is within fence_margin_m {self.margin_m:g} m of a fence "
                        f"zone's edge: no leg can reach it")
        return None
