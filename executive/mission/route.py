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
import traceback
from dataclasses import dataclass
from typing import Any, Sequence

METHODS = ("best", "nearest", "as-given")
EXACT_MAX = 12
NEIGHBOURS = 8
KICKS_PER_NODE = 15  # measured (bench/route.py): within 1 % of LKH at 200 PoIs in about 0.7 s
GLOBAL_KICKS = 0.25  # the share of kicks cut anywhere in the tour rather than nearby
_EPS = 1e-7


@dataclass(frozen=True)
class RoutePlan:
    """The planned order (indices into the PoIs as read), its length and the flight it needs."""

    order: tuple[int, ...]
    length_m: float  # from the take-off point through every PoI (and back, when closed)
    closed: bool
    method: str
    flight_time_s: float = 0.0
    battery_needed_pct: float | None = None  # of a full pack, with no reserve

    def summary(self) -> dict[str, Any]:
        return {"order": [i + 1 for i in self.order], "length_m": round(self.length_m, 1), "method": self.method,
                "closed": self.closed, "flight_time_s": round(self.flight_time_s, 1),
                "battery_needed_pct": None if self.battery_needed_pct is None else round(self.battery_needed_pct, 1)}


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
    return float(sum(d[a][b] for a, b in zip(nodes, nodes[1:])))


def plan_route(start: tuple[float, float], pois: Sequence[tuple[float, float]], method: str = "best",
               closed: bool = True, seed: int = 0) -> RoutePlan:
    """Order ``pois`` (lat, lon) to minimise the flown distance from ``start``."""
    if method not in METHODS:
        raise ValueError(f"method {method!r} is not one of {', '.join(METHODS)}")
    n = len(pois)
    if n == 0:
        raise ValueError("no PoIs to plan a route over")
    d = distance_matrix([start, *pois])
    if method == "as-given" or n == 1:
        order = list(range(n))
    elif method == "nearest":
        order = _nearest(d.tolist(), n)
    elif n <= EXACT_MAX:
        order = held_karp(d, closed)
    else:
        order = improve(d, _nearest(d.tolist(), n), closed, seed, points=[start, *pois])
    if method == "best" and closed and order[0] > order[-1]:
        # A closed tour flown either way is as long: which way came out can hang on a centimetre of the
        # start. One way always (the lower-numbered end first), so the same mission is planned the same
        # from the position before take-off and from home after a restart in the air.
        order = order[::-1]
    return RoutePlan(tuple(order), route_length(d, order, closed), closed, method)


def _nearest(d: list[list[float]], n: int) -> list[int]:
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
    size = m.shape[0]
    dist = m.tolist()
    k = min(NEIGHBOURS, size - 1)
    near = _neighbours(m, k, points, n)
    tour = [0] + [i + 1 for i in order] + ([] if closed else [n])
    search = _LocalSearch(dist, near, tour)
    search.run(set(range(size)))
    best, best_cost = list(search.tour), search.cost()
    rng = random.Random(seed)
    for _ in range(kicks if kicks is not None else KICKS_PER_NODE * size):
        search.tour = list(best)
        search.delta = 0.0
        touched = search.double_bridge(rng, window)
        search.run(touched)
        c = best_cost + search.delta  # the kick's and the moves' changes, not a sum over the tour
        if c < best_cost - _EPS:
            best, best_cost = list(search.tour), c
    i0 = best.index(0)
    ring = best[i0:] + best[:i0]
    if not closed:
        if ring[-1] != n:  # the dummy sits beside the start: walk away from it
            ring = [0] + ring[1:][::-1]
        ring = [c for c in ring if c != n]
    return [c - 1 for c in ring[1:]]


def _neighbours(m: Any, k: int, points: Sequence[tuple[float, float]] | None, n: int) -> list[list[int]]:
    """Each node's ``k`` nearest, and with ``points`` (lat, lon of nodes 0..n-1) the nearest two in each
    quadrant around it, so that a route can leave a dense cluster for the next one."""
    import numpy as np
    size = m.shape[0]
    ranked = np.argsort(m + np.diag(np.full(size, math.inf)), axis=1)
    near = [list(row[:k]) for row in ranked.tolist()]
    if points is None:
        return near
    lat = np.array([p[0] for p in points])
    lon = np.array([p[1] for p in points])
    for i in range(n):
        quadrant = (lat >= lat[i]).astype(int) * 2 + (lon >= lon[i]).astype(int)
        order = ranked[i]
        order = order[order < n]
        for q in range(4):
            picks = [int(j) for j in order[quadrant[order] == q][:2] if j != i]
            near[i] += [j for j in picks if j not in near[i]]
    for i in range(n, size):  # the open route's dummy node
        near[i] = list(ranked[i][:k])
    return [sorted(row, key=lambda j: float(m[i][j])) for i, row in enumerate(near)]


class _LocalSearch:
    """2-opt and Or-opt (segments of 1..3) over neighbour lists, with don't-look bits, on a closed tour."""

    def __init__(self, dist: list[list[float]], near: list[list[int]], tour: list[int]) -> None:
        self.dist, self.near, self.tour = dist, near, tour
        self.delta = 0.0  # the change in length since it was last reset

    def cost(self) -> float:
        t, d = self.tour, self.dist
        return sum(d[t[i - 1]][t[i]] for i in range(len(t)))

    def run(self, active: set[int]) -> None:
        t = self.tour
        n = len(t)
        self.pos = pos = [0] * n
        for i, c in enumerate(t):
            pos[c] = i
        queue = list(active)
        queued = set(active)
        while queue:
            a = queue.pop()
            queued.discard(a)
            changed = self._two_opt(a) or self._or_opt(a)
            if changed:
                for c in changed:
                    if c not in queued:
                        queued.add(c)
                        queue.append(c)

    def _two_opt(self, a: int) -> tuple[int, ...] | None:
        t, pos, d = self.tour, self.pos, self.dist
        n = len(t)
        for forward in (True, False):
            pa = pos[a]
            b = t[(pa + 1) % n] if forward else t[pa - 1]
            dab = d[a][b]
            for c in self.near[a]:
                dac = d[a][c]
                if dac >= dab:
                    break
                pc = pos[c]
                e = t[(pc + 1) % n] if forward else t[pc - 1]
                if c == b or e == a:
                    continue
                delta = dac + d[b][e] - dab - d[c][e]
                if delta < -_EPS:
                    self.delta += delta
                    if forward:
                        self._reverse(pos[b], pc)  # a b ... c e  ->  a c ... b e
                    else:
                        self._reverse(pc, pos[b])  # e c ... b a  ->  e b ... c a
                    return (a, b, c, e)
        return None

    def _reverse(self, i: int, j: int) -> None:
        """Reverse the tour from position i to j (inclusive, going forward, wrapping), or its complement."""
        t, pos = self.tour, self.pos
        n = len(t)
        length = (j - i) % n + 1
        if 2 * length > n:
            i, j = (j + 1) % n, (i - 1) % n
            length = n - length
        for _ in range(length // 2):
            ci, cj = t[i], t[j]
            t[i], t[j] = cj, ci
            pos[cj], pos[ci] = i, j
            i = (i + 1) % n
            j = (j - 1) % n

    def _or_opt(self, a: int) -> tuple[int, ...] | None:
        t, pos, d = self.tour, self.pos, self.dist
        n = len(t)
        if n < 8:
            return None
        for seg_len in (1, 2, 3):
            pa = pos[a]
            seg = [t[(pa + s) % n] for s in range(seg_len)]
            e = seg[-1]
            p, q = t[pa - 1], t[(pa + seg_len) % n]
            removed = d[p][a] + d[e][q] - d[p][q]
            if removed <= _EPS:
                continue
            inside = set(seg)
            for end, other in ((a, e), (e, a)):
                for c in self.near[end]:
                    if d[end][c] >= removed:
                        break
                    if c in inside:
                        continue
                    for cn in (t[(pos[c] + 1) % n], t[pos[c] - 1]):
                        if cn in inside or {c, cn} == {p, q}:
                            continue
                        # insert between c and cn with ``end`` next to c
                        added = d[c][end] + d[other][cn] - d[c][cn]
                        if added < removed - _EPS:
                            self.delta += added - removed
                            self._move(seg, c, cn, end)
                            return (p, q, c, cn, a, e)
        return None

    def _move(self, seg: list[int], c: int, cn: int, end: int) -> None:
        """Take ``seg`` out and put it between neighbours c and cn, ``end`` of it beside c."""
        inside = set(seg)
        rest = [x for x in self.tour if x not in inside]
        i = rest.index(c)
        j = (i + 1) % len(rest)
        piece = seg if seg[0] == end else seg[::-1]
        if rest[j] == cn:  # c then cn going forward: c end ... other cn
            rest[i + 1:i + 1] = piece
        else:  # cn then c going forward: cn other ... end c
            rest[i:i] = piece[::-1]
        self.tour = rest
        for k, x in enumerate(rest):
            self.pos[x] = k

    def double_bridge(self, rng: random.Random, window: int) -> set[int]:
        """A B C D -> A C B D over three cuts within ``window`` positions (one kick in GLOBAL_KICKS over the
        whole tour); returns the nodes at the cuts."""
        t = self.tour
        n = len(t)
        if n < 8:
            return set(t)
        window = n - 1 if rng.random() < GLOBAL_KICKS else min(n - 1, window)
        start = rng.randrange(n)
        cuts = sorted(rng.sample(range(1, window), 3))
        rotated = t[start:] + t[:start]
        i, j, k = cuts
        new = rotated[:i] + rotated[j:k] + rotated[i:j] + rotated[k:]
        d, r = self.dist, rotated
        after = r[k % n]
        self.delta += (d[r[i - 1]][r[j]] + d[r[k - 1]][r[i]] + d[r[j - 1]][after]
                       - d[r[i - 1]][r[i]] - d[r[j - 1]][r[j]] - d[r[k - 1]][after])
        self.tour = new
        touched = {new[x % n] for c in (0, i, j, k, i + (k - j), k) for x in (c - 1, c)}
        return touched


@dataclass(frozen=True)
class FlightModel:
    """How fast the vehicle flies and how long its pack lasts, for the estimate before take-off."""

    cruise_mps: float = 5.0
    climb_mps: float = 2.5
    descent_mps: float = 1.5
    endurance_s: float = 900.0  # flight time on a full pack

    def battery_pct(self, seconds: float) -> float:
        return 100.0 * seconds / self.endurance_s


@dataclass(frozen=True)
class Stop:
    """A point the route visits: where, at what height above home, and how long it holds there."""

    lat: float
    lon: float
    alt_m: float
    hold_s: float = 0.0


def estimate_flight_s(start: tuple[float, float], stops: Sequence[Stop], closed: bool, model: FlightModel) -> float:
    """Take-off climb, each leg at cruise speed (or the climb/descent it needs, if longer), the holds, the
    return leg when ``closed``, and the descent to the ground."""
    if not stops:
        return 0.0
    from pyproj import Geod
    geod = Geod(ellps="WGS84")
    lats = [start[0]] + [s.lat for s in stops] + ([start[0]] if closed else [])
    lons = [start[1]] + [s.lon for s in stops] + ([start[1]] if closed else [])
    _, _, legs = geod.inv(lons[:-1], lats[:-1], lons[1:], lats[1:])
    alts = [stops[0].alt_m] + [s.alt_m for s in stops] + ([stops[-1].alt_m] if closed else [])
    seconds = stops[0].alt_m / model.climb_mps
    for leg_m, a, b in zip(legs, alts, alts[1:]):
        climb = (b - a) / model.climb_mps if b > a else (a - b) / model.descent_mps
        seconds += max(float(leg_m) / model.cruise_mps, climb)
    seconds += sum(s.hold_s for s in stops)
    return seconds + alts[-1] / model.descent_mps


@dataclass(frozen=True)
class RouteParameters:
    """What PlanRoute (and ``bt-exec plan``) plan with: its ports, in one place."""

    altitude_m: float
    method: str = "best"
    end: str = "rtl"
    hold_s: float = 0.0
    cruise_speed_mps: float = FlightModel.cruise_mps
    climb_speed_mps: float = FlightModel.climb_mps
    descent_speed_mps: float = FlightModel.descent_mps
    endurance_min: float = FlightModel.endurance_s / 60
    battery_reserve_pct: float = 20.0
    max_distance_m: float = 0.0  # 0: no limit

    @property
    def model(self) -> FlightModel:
        return FlightModel(self.cruise_speed_mps, self.climb_speed_mps, self.descent_speed_mps,
                           self.endurance_min * 60.0)


def plan_pois(pois: Sequence[Any], start: tuple[float, float], p: RouteParameters,
              keep_order: bool = False) -> tuple[list[Any], RoutePlan]:
    """``pois`` (executive.mission.types.Poi) in flight order, and the route with its estimated flight."""
    method = "as-given" if keep_order else p.method
    closed = p.end == "rtl"
    route = plan_route(start, [(poi.lat, poi.lon) for poi in pois], method, closed)
    ordered = [pois[i] for i in route.order]
    stops = [Stop(poi.lat, poi.lon, poi.alt if poi.alt is not None else p.altitude_m,
                  poi.hold_s if poi.hold_s is not None else p.hold_s) for poi in ordered]
    seconds = estimate_flight_s(start, stops, closed, p.model)
    return ordered, RoutePlan(route.order, route.length_m, closed, method, seconds, p.model.battery_pct(seconds))


def beyond_fence(pois: Sequence[Any], start: tuple[float, float], max_distance_m: float) -> str | None:
    """Why a PoI is outside ``max_distance_m`` of ``start`` (0: no limit), or None."""
    from executive.mavlink.telemetry import distance_m
    if not max_distance_m:
        return None
    for number, poi in enumerate(pois, start=1):
        d = distance_m(*start, poi.lat, poi.lon)
        if d > max_distance_m:
            return (f"{poi.label(number)} ({poi.where}) is {d:.0f} m from home, beyond "
                    f"max_distance_m {max_distance_m:g} m")
    return None


def battery_shortfall(route: RoutePlan, charge_pct: float, reserve_pct: float) -> str | None:
    """Why ``charge_pct`` less ``reserve_pct`` cannot fly ``route``, or None."""
    needed = route.battery_needed_pct or 0.0
    if needed <= charge_pct - reserve_pct:
        return None
    return (f"not enough battery: the route needs about {needed:.0f} % of the pack ({route.length_m:.0f} m, "
            f"about {route.flight_time_s / 60:.1f} min); {charge_pct:.0f} % left less the {reserve_pct:g} % "
            f"reserve is {charge_pct - reserve_pct:.0f} %")


def _plan_to_file(source: str, target: str) -> None:
    """The worker's side: the arguments of :func:`plan_pois` from ``source``, its route (or the error) to
    ``target``, both pickled."""
    import pickle
    from pathlib import Path
    try:
        pois, start, p, keep_order = pickle.loads(Path(source).read_bytes())
        answer: tuple[str, Any] = ("ok", plan_pois(pois, start, p, keep_order)[1])  # the order, not the PoIs
    except Exception as exc:  # the worker reports every failure to the leaf, which fails with it
        answer = ("error", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}")
    Path(target).write_bytes(pickle.dumps(answer))


class RoutePlanning:
    """:func:`plan_pois` running in a worker process: a fresh interpreter (``python -c``), never a fork of the
    flight process (it has threads) nor multiprocessing's spawn (which re-imports the caller's main module).

    Arguments and answer go through files in a temporary folder, so neither side can block on a full pipe.
    ``done()`` does not block; ``result()`` returns what ``plan_pois`` returns (the PoIs given, in flight
    order, and the route) or raises RuntimeError with the worker's error; ``cancel()`` stops the worker.
    """

    def __init__(self, pois: Sequence[Any], start: tuple[float, float], p: RouteParameters,
                 keep_order: bool = False) -> None:
        import os
        import pickle
        import subprocess
        import sys
        import tempfile
        from pathlib import Path

        self._pois = list(pois)
        self._folder = tempfile.TemporaryDirectory(prefix="bt-exec-route-")
        source, self._target = Path(self._folder.name) / "in.pickle", Path(self._folder.name) / "out.pickle"
        source.write_bytes(pickle.dumps((self._pois, start, p, keep_order)))
        here = str(Path(__file__).resolve().parent.parent)  # importable as the flight process imports it
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, (here, os.environ.get("PYTHONPATH")))))
        self._proc = subprocess.Popen(
            [sys.executable, "-c", "import sys; from executive.mission.route import _plan_to_file; "
             "_plan_to_file(sys.argv[1], sys.argv[2])", str(source), str(self._target)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        self._answer: tuple[str, Any] | None = None

    def done(self) -> bool:
        if self._answer is None and self._proc.poll() is not None:
            import pickle
            try:
                self._answer = pickle.loads(self._target.read_bytes())
            except (OSError, EOFError, pickle.UnpicklingError):
                self._answer = ("error", f"the planning process ended (exit code {self._proc.returncode}) "
                                         "without an answer")
            self._folder.cleanup()
        return self._answer is not None

    def result(self) -> tuple[list[Any], RoutePlan]:
        if not self.done() or self._answer is None:
            raise RuntimeError("the route is still being planned")
        kind, value = self._answer
        if kind != "ok":
            raise RuntimeError(value)
        route: RoutePlan = value
        return [self._pois[i] for i in route.order], route

    def cancel(self) -> None:
        if self._proc.poll() is None:
            self._proc.kill()
            self._proc.wait(5)
        self._folder.cleanup()
