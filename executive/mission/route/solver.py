"""Route planning over the PoIs: the shortest order to visit them from the take-off point.

Distances are geodesics on the WGS84 ellipsoid (Karney's algorithm, through
pyproj's ``Geod``, all pairs in one vectorised call). The route starts at the
take-off point and, for ``end: rtl``, closes back to it; for ``end: land`` it
is open (it ends at the last PoI).

``method``:

* ``as-given``: the file's order;
* ``nearest``: always the nearest unvisited PoI next;
* ``best``: exact (Held–Karp dynamic programming) up to :data:`EXACT_MAX`
  PoIs; beyond, nearest-neighbour improved by 2-opt and Or-opt moves over
  neighbour lists (each node's nearest, and its nearest in each quadrant, so
  a route can leave a cluster), then iterated local search (double-bridge
  kicks, mostly over nearby segments), deterministic for a given input.

In flight, :class:`RoutePlanning` runs :func:`plan_pois` in a worker process:
the tree keeps ticking (an emergency is served while 200 PoIs are planned),
and numpy and pyproj are loaded there, never in the flight process.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any

from executive.mission.route import MAX_POIS
from executive.mission.route.local_search import EPS, LocalSearch, neighbour_lists

METHODS = ("best", "nearest", "as-given")


EXACT_MAX = 12
DENSE_MAX = 1000  # PoIs with a full distance matrix (8 MB, and its lists); beyond, planar.py


NEIGHBOURS = 8


KICKS_PER_NODE = 15  # measured (bench/route.py): within 1 % of LKH at 200 PoIs in about 0.7 s
KICKS_MAX = 3000  # the kicks of 200 PoIs: beyond, each kick costs more (copies of the tour) and gains less


def kick_budget(size: int) -> int:
    return min(KICKS_PER_NODE * size, KICKS_MAX)


@dataclass(frozen=True)
class RoutePlan:
    """The planned order (indices into the PoIs as read), its length and the flight it needs."""

    order: tuple[int, ...]
    length_m: float  # from the take-off point through every PoI (and back, when closed)
    closed: bool
    method: str
    flight_time_s: float = 0.0
    battery_needed_pct: float | None = None  # of a full pack, with no reserve
    # For each leg in flight order (from the take-off point, and back to it when closed): the (lat, lon) of the
    # fence-zone corners it turns at (executive.mission.route.detours); () for straight legs.
    detours: tuple[tuple[tuple[float, float], ...], ...] = ()
    farthest_return_m: float | None = None  # from the route's farthest point to its nearest landing place
    parameters: Any = field(default=None, compare=False)  # the RouteParameters it was planned with (to replan)

    def summary(self) -> dict[str, Any]:
        return {"order": [i + 1 for i in self.order], "length_m": round(self.length_m, 1), "method": self.method,
                "closed": self.closed, "flight_time_s": round(self.flight_time_s, 1),
                "battery_needed_pct": None if self.battery_needed_pct is None else round(self.battery_needed_pct, 1),
                "detour_points": sum(len(leg) for leg in self.detours),
                "farthest_return_m": None if self.farthest_return_m is None else round(self.farthest_return_m, 1)}


def distance_matrix(points: Sequence[tuple[float, float]]) -> Any:
    """Geodesic distances (m) on WGS84 between every pair of (lat, lon), as a numpy array."""
    import numpy as np
    from pyproj import Geod
    n = len(points)
    lat = np.array([p[0] for p in points], dtype=float)
    lon = np.array([p[1] for p in points], dtype=float)
    d = np.zeros((n, n))
    if n > 1:
        i, j = np.triu_indices(n, 1)
        _, _, s = Geod(ellps="WGS84").inv(lon[i], lat[i], lon[j], lat[j])
        d[i, j] = s
        d[j, i] = s
    return d


def route_length(d: Any, order: Sequence[int], closed: bool) -> float:
    """Length of start (node 0) -> PoIs ``order`` (0-based, node i+1) [-> start]."""
    nodes = [0] + [i + 1 for i in order] + ([0] if closed else [])
    return float(sum(d[a][b] for a, b in pairwise(nodes)))


def plan_route(start: tuple[float, float], pois: Sequence[tuple[float, float]], method: str = "best",
               closed: bool = True, seed: int = 0, matrix: Any = None) -> RoutePlan:
    """Order ``pois`` (lat, lon) to minimise the flown distance from ``start``; ``matrix`` (over the start and
    the PoIs) in place of the straight geodesics, where legs go around fence zones."""
    if method not in METHODS:
        raise ValueError(f"method {method!r} is not one of {', '.join(METHODS)}")
    n = len(pois)
    if n == 0:
        raise ValueError("no PoIs to plan a route over")
    if n > MAX_POIS:
        raise ValueError(f"{n} PoIs: more than a route is planned over (at most {MAX_POIS})")
    if n > DENSE_MAX and method != "as-given" and matrix is None:
        return _plan_large(start, pois, method, closed, seed)
    d = distance_matrix([start, *pois]) if matrix is None else matrix
    if method == "as-given" or n == 1:
        order = list(range(n))
    elif method == "nearest":
        order = nearest_tour(d.tolist(), n)
    elif n <= EXACT_MAX:
        order = held_karp(d, closed)
    else:
        order = improve(d, nearest_tour(d.tolist(), n), closed, seed, points=[start, *pois])
    if method == "best" and closed and order[0] > order[-1]:
        # A closed tour flown either way is as long: which way came out can hang on a centimetre of the
        # start. One way always (the lower-numbered end first), so the same mission is planned the same
        # from the position before take-off and from home after a restart in the air.
        order = order[::-1]
    return RoutePlan(tuple(order), route_length(d, order, closed), closed, method)


def _plan_large(start: tuple[float, float], pois: Sequence[tuple[float, float]], method: str, closed: bool,
                seed: int) -> RoutePlan:
    """``nearest`` and ``best`` over more than DENSE_MAX PoIs, in memory linear in the PoIs (planar.py)."""
    from executive.mission.route import planar
    points = [start, *pois]
    xs, ys = planar.project(points)
    tour = [i - 1 for i in planar.nearest_order(xs, ys)]
    if method == "best":
        dist, _ = planar.rows(xs, ys, closed)
        near = planar.neighbour_lists(xs, ys, NEIGHBOURS, closed)
        tour = _improve(dist, near, len(points), tour, closed, seed, None, 30)
        if closed and tour[0] > tour[-1]:
            tour = tour[::-1]
    nodes = [0] + [i + 1 for i in tour] + ([0] if closed else [])
    return RoutePlan(tuple(tour), planar.geodesic_length(points, nodes), closed, method)


def nearest_tour(d: list[list[float]], n: int) -> list[int]:
    order, here, left = [], 0, set(range(1, n + 1))
    while left:
        here = min(left, key=lambda k: (d[here][k], k))
        left.remove(here)
        order.append(here - 1)
    return order


def held_karp(d: Any, closed: bool) -> list[int]:
    """The exact shortest order (0-based PoIs) by dynamic programming over subsets, layer by layer."""
    import numpy as np
    n = d.shape[0] - 1
    full = 1 << n
    inf = math.inf
    cost = np.full((full, n), inf)
    parent = np.full((full, n), -1, dtype=np.int64)
    masks = np.arange(full)
    bits = np.array([(masks >> k) & 1 for k in range(n)])  # bits[k][mask]
    popcount = bits.sum(axis=0)
    for k in range(n):
        cost[1 << k, k] = d[0, k + 1]
    between = d[1:, 1:]
    for size in range(2, n + 1):
        layer = masks[popcount == size]
        for k in range(n):
            with_k = layer[bits[k][layer] == 1]
            prev = with_k ^ (1 << k)
            totals = cost[prev] + between[:, k]  # from each j to k
            totals[:, k] = inf
            best = totals.argmin(axis=1)
            cost[with_k, k] = totals[np.arange(len(with_k)), best]
            parent[with_k, k] = best
    last_leg = d[1:, 0] if closed else np.zeros(n)
    ends = cost[full - 1] + last_leg
    k = int(ends.argmin())
    order, mask = [], full - 1
    while k >= 0:
        order.append(k)
        k, mask = int(parent[mask, k]), mask ^ (1 << k)
    return order[::-1]


def improve(d: Any, order: list[int], closed: bool, seed: int = 0, kicks: int | None = None,
            points: Sequence[tuple[float, float]] | None = None, window: int = 30) -> list[int]:
    """2-opt and Or-opt to a local optimum, then iterated local search; returns the best order found.

    The route is solved as a closed tour over the start (node 0) and the PoIs;
    an open route gets a dummy node joined to the start at no cost and to every
    PoI at a large one, so that exactly one PoI ends the route.
    """
    import numpy as np
    n = d.shape[0]
    if closed:
        m = d
    else:
        big = float(d.max()) * 4 + 1.0
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = d
        m[n, :n] = big
        m[:n, n] = big
        m[n, 0] = m[0, n] = 0.0
    near = neighbour_lists(m, min(NEIGHBOURS, m.shape[0] - 1), points, n)
    return _improve(m.tolist(), near, n, order, closed, seed, kicks, window)


def _improve(dist: Any, near: list[list[int]], n: int, order: list[int], closed: bool, seed: int,
             kicks: int | None, window: int) -> list[int]:
    """``improve`` over the search's distances and neighbour lists (n nodes, the dummy after them if open)."""
    size = n + (0 if closed else 1)
    tour = [0] + [i + 1 for i in order] + ([] if closed else [n])
    search = LocalSearch(dist, near, tour)
    search.run(set(range(size)))
    best, best_pos, best_cost = list(search.tour), list(search.pos), search.cost()
    rng = random.Random(seed)
    for _ in range(kicks if kicks is not None else kick_budget(size)):
        search.restore(best, best_pos)
        search.delta = 0.0
        touched = search.double_bridge(rng, window)
        search.run(touched)
        c = best_cost + search.delta  # the kick's and the moves' changes, not a sum over the tour
        if c < best_cost - EPS:
            best, best_pos, best_cost = list(search.tour), list(search.pos), c
    i0 = best.index(0)
    ring = best[i0:] + best[:i0]
    if not closed:
        if ring[-1] != n:  # the dummy sits beside the start: walk away from it
            ring = [0] + ring[1:][::-1]
        ring = [c for c in ring if c != n]
    return [c - 1 for c in ring[1:]]
