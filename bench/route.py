"""Route length and planning time of PlanRoute's `best`, against the exact optimum and against LKH.

    .venv/bin/pip install -e '.[bench]'    # elkai: LKH, the reference solver (never used by the executive)
    .venv/bin/python -m bench route

n <= 12: Held-Karp against brute force is in the tests; here the heuristic
(`improve`, which `best` uses beyond 12) is also run on those instances and
compared with the exact optimum. Routes among fence zones: 30 and 100 PoIs among 10 exclusion circles, with
their detours (goal: 100 PoIs planned in a few seconds). n = 50, 100, 200: `best` against LKH (elkai,
10 runs, distances in centimetres), on random (uniform over about 5 km) and
clustered (Gaussian clusters of about 200 m) instances, five seeds each.
Goal: within 1 % of LKH, and 200 PoIs in under 1 s. Then 1000 to 10000 PoIs,
each planned once in a process of its own (its peak RSS is the route's memory
on top of numpy and pyproj): beyond 1000 no distance matrix is made.
"""

from __future__ import annotations

import json
import random
import statistics
import sys
import time
from itertools import pairwise
from pathlib import Path

from bench.common import Figure, measured, save
from executive.mission.fence import FenceShape
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.route.solver import distance_matrix, held_karp, improve, nearest_tour, plan_route, route_length
from executive.mission.types import Poi

ROOT = Path(__file__).resolve().parent.parent
START = (-30.0732, -51.1178)
SEEDS = range(5)


def instance(n: int, kind: str, seed: int) -> list[tuple[float, float]]:
    r = random.Random(f"{kind}-{n}-{seed}")
    if kind == "random":
        return [(START[0] + r.uniform(-0.025, 0.025), START[1] + r.uniform(-0.025, 0.025)) for _ in range(n)]
    centres = [(START[0] + r.uniform(-0.025, 0.025), START[1] + r.uniform(-0.025, 0.025))
               for _ in range(max(2, n // 20))]
    return [(c[0] + r.gauss(0, 0.002), c[1] + r.gauss(0, 0.002)) for c in (r.choice(centres) for _ in range(n))]


def zoned_instance(n: int, seed: int) -> tuple[list[tuple[float, float]], tuple[FenceShape, ...]]:
    """``n`` PoIs over about 5 km among 10 exclusion circles, none of them in a circle or its margin."""
    from executive.mission.geodesy import distance_m
    r = random.Random(f"zones-{n}-{seed}")
    zones = []
    while len(zones) < 10:
        centre = (START[0] + r.uniform(-0.02, 0.02), START[1] + r.uniform(-0.02, 0.02))
        radius = r.uniform(60, 150)
        if distance_m(*centre, *START) > radius + 50:
            zones.append(FenceShape(False, center=centre, radius_m=radius))
    pts: list[tuple[float, float]] = []
    while len(pts) < n:
        p = (START[0] + r.uniform(-0.025, 0.025), START[1] + r.uniform(-0.025, 0.025))
        if all(distance_m(*z.center, *p) > z.radius_m + 20 for z in zones if z.center):
            pts.append(p)
    return pts, tuple(zones)


def lkh_length(d) -> float:
    import elkai
    import numpy as np
    tour = elkai.DistanceMatrix(np.round(d * 100).astype(int).tolist()).solve_tsp(runs=10)
    return float(sum(d[a][b] for a, b in pairwise(tour)))


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    figures: list[Figure] = []
    lines = ["exact (Held-Karp) vs the heuristic, closed routes:"]
    seeds = range(1) if quick else SEEDS
    for n in ((8,) if quick else (8, 10, 12)):
        gaps, times = [], []
        for seed in seeds:
            pts = instance(n, "random", seed)
            d = distance_matrix([START, *pts])
            t = time.perf_counter()
            exact = route_length(d, held_karp(d, True), True)
            times.append(time.perf_counter() - t)
            heuristic = route_length(d, improve(d, nearest_tour(d.tolist(), n), True, points=[START, *pts]), True)
            gaps.append(100 * (heuristic / exact - 1))
        figures.append(Figure("route", f"{n} PoIs, random", "Held-Karp", times,
                              extra={"heuristic_worst_gap_pct": round(max(gaps), 3)}))
        lines.append(f"  n={n:3d}: heuristic {max(gaps):.2f} % above the optimum at worst; "
                     f"Held-Karp {statistics.median(times) * 1000:.1f} ms (median)")
    lines.append("best vs LKH (elkai), closed routes:")
    for n in ((50,) if quick else (50, 100, 200)):
        for kind in ("random", "clustered"):
            gaps, times, lkh_times = [], [], []
            for seed in seeds:
                pts = instance(n, kind, seed)
                t = time.perf_counter()
                plan = plan_route(START, pts, "best", closed=True)
                times.append(time.perf_counter() - t)
                t = time.perf_counter()
                reference = lkh_length(distance_matrix([START, *pts]))
                lkh_times.append(time.perf_counter() - t)
                gaps.append(100 * (plan.length_m / reference - 1))
            case = f"{n} PoIs, {kind}"
            figures.append(Figure("route", case, "best", times, extra={
                "gap_mean_pct": round(statistics.mean(gaps), 3), "gap_worst_pct": round(max(gaps), 3)}))
            figures.append(Figure("route", case, "LKH (elkai)", lkh_times))
            lines.append(f"  n={n:3d} {kind:9s}: {statistics.mean(gaps):+.2f} % mean, {max(gaps):+.2f} % worst; "
                         f"planned in {statistics.median(times):.2f} s median, {max(times):.2f} s worst")
    lines.append("routes around fence zones (10 exclusion circles of 60-150 m, 5 m margin), closed:")
    for n in ((30,) if quick else (30, 100)):
        times, points, stretch = [], [], []
        for seed in seeds:
            pts, zones = zoned_instance(n, seed)
            t = time.perf_counter()
            _, plan = plan_pois([Poi(lat, lon) for lat, lon in pts], START, RouteParameters(altitude_m=30),
                                zones=zones, home=START)
            times.append(time.perf_counter() - t)
            points.append(sum(len(leg) for leg in plan.detours))
            stretch.append(100 * (plan.length_m / plan_route(START, pts, "best", closed=True).length_m - 1))
        figures.append(Figure("route", f"{n} PoIs among 10 zones", "best with detours", times, extra={
            "detour_points_median": statistics.median(points), "length_vs_straight_pct": round(
                statistics.median(stretch), 2)}))
        lines.append(f"  n={n:3d}: planned in {statistics.median(times):.2f} s median, {max(times):.2f} s worst; "
                     f"{statistics.median(points):.0f} detour points, {statistics.median(stretch):+.1f} % in length "
                     f"against the straight route through the zones (its own order)")
    lines.append("large routes (no distance matrix beyond 1000 PoIs), one run each, in a process of its own:")
    for n in ((1001,) if quick else LARGE):
        try:
            used = measured([sys.executable, "-c", _LARGE.format(n=n)], ROOT)
            if used.code != 0:
                raise RuntimeError(f"exit {used.code}")
            got = json.loads(used.out)
            fig = Figure("route", f"{n} PoIs, random", "best", [got["seconds"]],
                         extra={"peak_rss_mb": round(used.rss_mb, 1), "length_m": got["length_m"]})
            lines.append(f"  n={n:5d}: planned in {got['seconds']:.1f} s, peak RSS {used.rss_mb:.0f} MB")
        except Exception as exc:  # said, never hidden
            fig = Figure("route", f"{n} PoIs, random", "best", error=f"{type(exc).__name__}: {exc}"[:160])
            lines.append(f"  n={n:5d}: failed: {fig.error}")
        figures.append(fig)
    save("route", figures)
    return "\n".join(lines)


LARGE = (1000, 2000, 5000, 10000)
_LARGE = """
import json, time
from bench.route import instance, START
from executive.mission.route.solver import plan_route
pts = instance({n}, "random", 0)
t = time.perf_counter()
plan = plan_route(START, pts, "best", closed=True)
print(json.dumps({{"seconds": time.perf_counter() - t, "length_m": plan.length_m}}))
"""


if __name__ == "__main__":
    print(run())
