"""Distances for routes too large for an n x n matrix: a local plane, neighbours found block by block.

Beyond :data:`executive.mission.route.solver.DENSE_MAX` points the route is
searched on a local equirectangular plane around the points' centre (metres
east and north; over the tens of kilometres a multicopter flies, within a few
parts in a thousand of the geodesic, and only the order comes from it: the
route's length is the geodesic one). Memory stays linear in the points: a
distance is computed when the search asks for it, each point's neighbours are
found over blocks of rows, and the first tour walks a grid of buckets.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

EARTH_RADIUS_M = 6_371_008.8  # the mean radius (IUGG); the plane only orders the route
BLOCK_ROWS = 256  # rows of squared distances held at once while neighbours are found


def project(points: Sequence[tuple[float, float]]) -> tuple[list[float], list[float]]:
    """(x east, y north) in metres of each (lat, lon), on the plane tangent at the points' centre."""
    lat0 = sum(p[0] for p in points) / len(points)
    lon0 = _mean_longitude([p[1] for p in points])
    k = math.cos(math.radians(lat0))
    xs = [EARTH_RADIUS_M * k * math.radians(_wrap(lon - lon0)) for _, lon in points]
    ys = [EARTH_RADIUS_M * math.radians(lat - lat0) for lat, _ in points]
    return xs, ys


def _wrap(dlon: float) -> float:
    return (dlon + 180.0) % 360.0 - 180.0


def _mean_longitude(lons: list[float]) -> float:
    return math.degrees(math.atan2(sum(math.sin(math.radians(v)) for v in lons),
                                   sum(math.cos(math.radians(v)) for v in lons)))


class PlanarRow:
    """``row[b]``: the distance (m) from this row's point to point ``b``; to the open route's dummy node, 0 from
    the start and ``far`` from any other point."""

    __slots__ = ("dummy", "to_dummy", "x", "xs", "y", "ys")

    def __init__(self, a: int, xs: list[float], ys: list[float], dummy: int, far: float) -> None:
        self.x, self.y, self.xs, self.ys = xs[a], ys[a], xs, ys
        self.dummy, self.to_dummy = dummy, (0.0 if a == 0 else far)

    def __getitem__(self, b: int) -> float:
        if b == self.dummy:
            return self.to_dummy
        return math.hypot(self.x - self.xs[b], self.y - self.ys[b])


class DummyRow:
    """The open route's dummy node: beside the start, far from every PoI, so that one PoI ends the route."""

    __slots__ = ("far",)

    def __init__(self, far: float) -> None:
        self.far = far

    def __getitem__(self, b: int) -> float:
        return 0.0 if b == 0 else self.far


def rows(xs: list[float], ys: list[float], closed: bool) -> tuple[list[Any], float]:
    """The search's ``dist[a][b]`` (with the dummy node last for an open route), and the dummy's distance."""
    n = len(xs)
    far = 4.0 * (max(xs) - min(xs) + max(ys) - min(ys)) + 1.0
    dummy = -1 if closed else n
    out: list[Any] = [PlanarRow(a, xs, ys, dummy, far) for a in range(n)]
    if not closed:
        out.append(DummyRow(far))
    return out, far


def neighbour_lists(xs: list[float], ys: list[float], k: int, closed: bool) -> list[list[int]]:
    """Each point's ``k`` nearest and the nearest two in each quadrant around it (so that a route can leave a
    dense cluster for the next), nearest first; for an open route the dummy node sits beside the start."""
    import numpy as np
    n = len(xs)
    x, y = np.array(xs), np.array(ys)
    near: list[list[int]] = []
    for lo in range(0, n, BLOCK_ROWS):
        hi = min(n, lo + BLOCK_ROWS)
        d2 = (x[lo:hi, None] - x[None, :]) ** 2 + (y[lo:hi, None] - y[None, :]) ** 2
        d2[np.arange(hi - lo), np.arange(lo, hi)] = np.inf
        take = min(k, n - 1)
        nearest = np.argpartition(d2, take - 1, axis=1)[:, :take] if take > 0 else np.zeros((hi - lo, 0), int)
        east = x[None, :] >= x[lo:hi, None]
        north = y[None, :] >= y[lo:hi, None]
        picks = [nearest]
        for quadrant in (east & north, east & ~north, ~east & north, ~east & ~north):
            masked = np.where(quadrant, d2, np.inf)
            two = np.argpartition(masked, 1, axis=1)[:, :2] if n > 2 else np.argsort(masked, axis=1)[:, :2]
            two = np.where(np.isfinite(np.take_along_axis(masked, two, axis=1)), two, -1)
            picks.append(two)
        merged = np.concatenate(picks, axis=1)
        for row, i in enumerate(range(lo, hi)):
            chosen = sorted({int(j) for j in merged[row] if j >= 0 and j != i}, key=lambda j: float(d2[row, j]))
            near.append(chosen)
    if not closed:
        near[0].insert(0, n)
        near.append([0] + near[0][1:k])
    return near


def nearest_order(xs: list[float], ys: list[float]) -> list[int]:
    """Points 1..n-1 in nearest-neighbour order from point 0, over a grid of buckets (about two points each)."""
    n = len(xs)
    if n <= 1:
        return []
    width = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
    cell = width / max(1.0, math.sqrt(n / 2.0))
    x0, y0 = min(xs), min(ys)
    buckets: dict[tuple[int, int], list[int]] = {}
    for i in range(1, n):
        buckets.setdefault((int((xs[i] - x0) // cell), int((ys[i] - y0) // cell)), []).append(i)
    span = int(width // cell) + 1
    order: list[int] = []
    here = 0
    while buckets:
        cx, cy = int((xs[here] - x0) // cell), int((ys[here] - y0) // cell)
        best, best_d = -1, math.inf
        for r in range(span + 1):
            if best >= 0 and (r - 1) * cell > best_d:
                break  # every point of this ring or beyond is farther than the best found
            for key in _ring(cx, cy, r):
                for j in buckets.get(key, ()):
                    d = math.hypot(xs[here] - xs[j], ys[here] - ys[j])
                    if d < best_d or (d == best_d and j < best):
                        best, best_d = j, d
        key = (int((xs[best] - x0) // cell), int((ys[best] - y0) // cell))
        buckets[key].remove(best)
        if not buckets[key]:
            del buckets[key]
        order.append(best)
        here = best
    return order


def _ring(cx: int, cy: int, r: int) -> list[tuple[int, int]]:
    if r == 0:
        return [(cx, cy)]
    side = range(-r, r + 1)
    return ([(cx + d, cy - r) for d in side] + [(cx + d, cy + r) for d in side]
            + [(cx - r, cy + d) for d in side[1:-1]] + [(cx + r, cy + d) for d in side[1:-1]])


def geodesic_length(points: Sequence[tuple[float, float]], nodes: Sequence[int]) -> float:
    """The length (m) of the path through ``nodes`` (indices into ``points``) on WGS84, as the dense matrix has it."""
    import numpy as np
    from pyproj import Geod
    if len(nodes) < 2:
        return 0.0
    lat = np.array([points[i][0] for i in nodes])
    lon = np.array([points[i][1] for i in nodes])
    _, _, s = Geod(ellps="WGS84").inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    return float(np.sum(s))
