"""A fleet's allocation (executive.fleet.allocation, OR-Tools routing): its time and its makespan, against the
solver's own best in 60 s and against one vehicle flying everything.

    .venv/bin/pip install -e '.[fleet]'    # OR-Tools
    .venv/bin/python -m bench fleet

Instances at Campus do Vale: PoIs uniform over a square east of home (1 km for 100 PoIs, 1.2 km for 1,000),
the vehicles' homes 3 m apart, 25-minute packs with a 20 % reserve, layers 5 m apart from 40 m. 100 PoIs over
3 vehicles at the default time limit (1.5 s) and at 10 s, three seeds; 1,000 over 10 at 1.5 s and 10 s, once.
Goal: 100 over 3 in under 2 s, within 5 % of the 60 s makespan. The allocation time is wall time (the solver's
limit is wall time): on a loaded machine the search gets less of a core in it; its CPU time is given beside it.
"""

from __future__ import annotations

import random
import statistics
import time
from typing import Any

from bench.common import Figure, save

HOME = (-30.0720, -51.1200)
REFERENCE_S = 60.0


def instance(n: int, side_m: float, seed: int) -> list[Any]:
    from pyproj import Geod

    from executive.mission.types import Poi
    geod = Geod(ellps="WGS84")
    r = random.Random(f"fleet-{n}-{seed}")
    pois = []
    for k in range(n):
        lon, lat, _ = geod.fwd(HOME[1], HOME[0], 0.0, r.uniform(-side_m / 2, side_m / 2))
        lon, lat, _ = geod.fwd(lon, lat, 90.0, 50.0 + r.uniform(0, side_m))
        pois.append(Poi(lat, lon, where=f"bench:{k + 1}"))
    return pois


def vehicles(k: int) -> list[Any]:
    from pyproj import Geod

    from executive.fleet.allocation import VehicleStart
    from executive.mission.route.estimate import FlightModel
    geod = Geod(ellps="WGS84")
    out = []
    for v in range(k):
        lon, lat, _ = geod.fwd(HOME[1], HOME[0], 90.0, 3.0 * v) if v else (HOME[1], HOME[0], 0.0)
        out.append(VehicleStart(f"v{v + 1}", lat, lon, (lat, lon), FlightModel(endurance_s=1500.0), 100.0, 20.0,
                                40.0 + 5.0 * v))
    return out


def _timed(starts: list[Any], pois: list[Any], limit: float) -> tuple[Any, float, float]:
    from executive.fleet.allocation import allocate
    wall, cpu = time.perf_counter(), time.process_time()
    got = allocate(starts, pois, "makespan", limit, compare=False)
    return got, time.perf_counter() - wall, time.process_time() - cpu


def case(n: int, k: int, side_m: float, seeds: range, limits: tuple[float, ...], reference_s: float,
         figures: list[Figure], lines: list[str]) -> None:
    from executive.fleet.allocation import _single_vehicle_s
    starts = vehicles(k)
    runs: dict[float, list[tuple[float, float, float, float, float, int]]] = {limit: [] for limit in limits}
    for seed in seeds:
        pois = instance(n, side_m, seed)
        best, _, _ = _timed(starts, pois, reference_s)
        single = _single_vehicle_s(starts[0], pois)
        for limit in limits:
            got, wall, cpu = _timed(starts, pois, limit)
            reference = min(best.makespan_s, got.makespan_s)
            runs[limit].append((wall, cpu, got.makespan_s, reference, single,
                                len(got.uncovered) + len(best.uncovered)))
    label = f"{n} PoIs over {k} vehicles"
    for limit, got_runs in runs.items():
        walls, cpus, spans, refs, singles, lost = (list(column) for column in zip(*got_runs))
        gaps = [100 * (s / r - 1) for s, r in zip(spans, refs)]
        figures.append(Figure("fleet", label, f"OR-Tools, {limit:g} s limit", walls, extra={
            "cpu_s": [round(c, 2) for c in cpus], "makespan_s": [round(s, 1) for s in spans],
            f"best_{reference_s:g}s_makespan_s": [round(r, 1) for r in refs],
            "gap_pct": [round(g, 2) for g in gaps], "single_vehicle_s": [round(s, 1) for s in singles],
            "uncovered": sum(lost)}))
        alone = statistics.median(singles)
        lines.append(f"  {label}, {limit:g} s limit: allocated in {statistics.median(walls):.2f} s wall "
                     f"({statistics.median(cpus):.2f} s CPU), makespan {statistics.median(spans) / 60:.1f} min, "
                     f"{statistics.mean(gaps):+.1f} % mean ({max(gaps):+.1f} % worst) against the {reference_s:g} s "
                     f"search's {statistics.median(refs) / 60:.1f} min; one vehicle alone {alone / 60:.1f} min "
                     f"({alone / statistics.median(spans):.1f}x)" + (f"; {sum(lost)} PoIs uncovered" if sum(lost)
                                                                    else ""))


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    figures: list[Figure] = []
    lines = ["multi-depot allocation, makespan (the last landing), PlanRoute's estimate:"]
    if quick:
        case(20, 2, 500.0, range(1), (0.5,), 1.0, figures, lines)
    else:
        case(100, 3, 1000.0, range(3), (1.5, 10.0), REFERENCE_S, figures, lines)
        case(1000, 10, 1200.0, range(1), (1.5, 10.0), REFERENCE_S, figures, lines)
    save("fleet", figures, notes=["wall time on a machine shared with other work: the search's share of a core "
                                  "is its CPU time"])
    return "\n".join(lines)


if __name__ == "__main__":
    print(run())
