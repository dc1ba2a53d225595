"""Route length and planning time of PlanRoute's `best`, against the exact optimum and against LKH.

    .venv/bin/pip install -e '.[bench]'    # elkai: LKH, the reference solver (never used by the executive)
    .venv/bin/python -m bench route

n <= 12: Held-Karp against brute force is in the tests; here the heuristic
(`improve`, which `best` uses beyond 12) is also run on those instances and
compared with the exact optimum. n = 50, 100, 200: `best` against LKH (elkai,
10 runs, distances in centimetres), on random (uniform over about 5 km) and
clustered (Gaussian clusters of about 200 m) instances, five seeds each.
Goal: within 1 % of LKH, and 200 PoIs in under 1 s.
"""

from __future__ import annotations

import random
import statistics
import time

from executive.mission.route.solver import distance_matrix, held_karp, improve, nearest_tour, plan_route, route_length

START = (-30.0732, -51.1178)
SEEDS = range(5)


def instance(n: int, kind: str, seed: int) -> list[tuple[float, float]]:
    r = random.Random(f"{kind}-{n}-{seed}")
    if kind == "random":
        return [(START[0] + r.uniform(-0.025, 0.025), START[1] + r.uniform(-0.025, 0.025)) for _ in range(n)]
    centres = [(START[0] + r.uniform(-0.025, 0.025), START[1] + r.uniform(-0.025, 0.025))
               for _ in range(max(2, n // 20))]
    return [(c[0] + r.gauss(0, 0.002), c[1] + r.gauss(0, 0.002)) for c in (r.choice(centres) for _ in range(n))]


def lkh_length(d) -> float:
    import elkai
    import numpy as np
    tour = elkai.DistanceMatrix(np.round(d * 100).astype(int).tolist()).solve_tsp(runs=10)
    return float(sum(d[a][b] for a, b in zip(tour, tour[1:])))


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        main(quick)
    return buf.getvalue().rstrip()


def main(quick: bool = False) -> None:
    seeds = range(1) if quick else SEEDS
    print("exact (Held-Karp) vs the heuristic, closed routes:")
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
        print(f"  n={n:3d}: heuristic {max(gaps):.2f} % above the optimum at worst; "
              f"Held-Karp {statistics.median(times) * 1000:.1f} ms (median)")
    print("best vs LKH (elkai), closed routes:")
    for n in ((50,) if quick else (50, 100, 200)):
        for kind in ("random", "clustered"):
            gaps, times = [], []
            for seed in seeds:
                pts = instance(n, kind, seed)
                t = time.perf_counter()
                plan = plan_route(START, pts, "best", closed=True)
                times.append(time.perf_counter() - t)
                gaps.append(100 * (plan.length_m / lkh_length(distance_matrix([START, *pts])) - 1))
            print(f"  n={n:3d} {kind:9s}: {statistics.mean(gaps):+.2f} % mean, {max(gaps):+.2f} % worst; "
                  f"planned in {statistics.median(times):.2f} s median, {max(times):.2f} s worst")


if __name__ == "__main__":
    main()
