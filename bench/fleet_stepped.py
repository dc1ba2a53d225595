"""Fleet missions on the stepped clock, in one process (executive.campaign.stepped_fleet): CPU seconds per three-vehicle
mission, and a large simulated fleet over one survey area (allocated, flown, five drop-outs re-allocated): the
coordinator's CPU and memory, the API calls per vehicle, the allocation and re-allocation times.

``python -m bench fleet_stepped`` (or ``python bench/fleet_stepped.py [--sizes 10,25,50,100] [--profile]``).
``--repeat`` flies each large fleet twice, each in a process of its own with its own string hashes, and compares
every tlog, flight log, summary and the coordinator's log byte for byte.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.common import Figure, save

ROOT = Path(__file__).resolve().parent.parent
# Three PoIs over three vehicles east of the Campus do Vale home: the campaign's small fleet mission.
BIG_AREA_M = (400.0, 250.0)  # east, north (missions/grid.yaml: max_distance_m 500)
SPACING_M = 6.0  # 66 transects: bands for up to 66 vehicles (more vehicles: closer transects, one each)
ROW = 50  # vehicles a row of homes, 8 m apart east; the next row 8 m south
CEILING_M = 120.0  # missions/grid.yaml's max_altitude_m: the top layer stays under it
SMALL_WORK = [[-30.0724, -51.1194], [-30.0724, -51.1189], [-30.0727, -51.1194], [-30.0727, -51.1189],
              [-30.0730, -51.1194], [-30.0730, -51.1189]]


def small_world(number: int = 1, faults: dict[str, list[str]] | None = None) -> Any:
    import yaml

    from executive.campaign.fleet_world import FleetWorld
    doc = yaml.safe_load((ROOT / "missions" / "fleet.yaml").read_text())
    doc["mission"] = str(ROOT / "missions" / "survey.yaml")
    doc["work"] = SMALL_WORK
    return FleetWorld(7, number, doc, {"charlie": "px4"}, faults or {}, [])


def big_area(folder: Path) -> Path:
    """A field of BIG_AREA_M east of the Campus do Vale home, as KML (the field's own is 125 x 100 m)."""
    east, north = BIG_AREA_M
    lat0, lon0 = -30.0722, -51.1195
    dlat, dlon = north / 111_320, east / (111_320 * 0.8655)
    ring = [(lon0, lat0), (lon0 + dlon, lat0), (lon0 + dlon, lat0 - dlat), (lon0, lat0 - dlat), (lon0, lat0)]
    text = " ".join(f"{x:.6f},{y:.6f},0" for x, y in ring)
    path = folder / "big-field.kml"
    path.write_text('<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2"><Document>'
                    f"<Placemark><name>big field</name><Polygon><outerBoundaryIs><LinearRing><coordinates>{text}"
                    "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></Document></kml>")
    return path


def spacing_m(n: int) -> float:
    """Transects SPACING_M apart, or closer where the fleet has more vehicles than the field has transects."""
    return SPACING_M if BIG_AREA_M[0] / SPACING_M >= n else round(BIG_AREA_M[0] / (n + 1), 2)


def separation_m(n: int) -> float:
    """The world's horizontal_m: adjacent bands are flown side by side on one level, so it stays under their
    spacing (at 100 vehicles 3.96 m apart, 6 m held neighbours on every pass)."""
    return min(6.0, round(0.75 * spacing_m(n), 2))


def big_world(n: int, dropouts: int, area: Path) -> Any:
    """n vehicles in rows of ROW, 8 m apart, east and south of the field's home, over a survey of a field of
    BIG_AREA_M (transects :func:`spacing_m` apart); ``dropouts`` of them spread over the fleet with a battery fault
    35 s after their start and one every 5 s after, their bands half flown. Layers 1 m apart from 40 m, lower for a
    fleet whose top layer would pass CEILING_M."""
    import yaml

    from executive.campaign.fleet_world import FleetWorld
    grid = yaml.safe_load((ROOT / "missions" / "fleet-grid.yaml").read_text())
    grid["mission"] = str(ROOT / "missions" / "grid.yaml")
    grid["work"]["survey"]["area"]["file"] = str(area)
    survey = grid["work"]["survey"]
    for key in ("camera", "front_overlap_pct", "side_overlap_pct"):
        survey.pop(key, None)
    survey.update(spacing_m=spacing_m(n), trigger_distance_m=30)
    grid["allocation"] = {"objective": "makespan", "time_limit_s": 2}
    lowest = min(40.0, CEILING_M - n)
    vehicles = []
    for k in range(n):
        row, place = divmod(k, ROW)
        vehicle: dict[str, Any] = {"name": f"v{k + 1:03d}", "connection": f"udpin:0.0.0.0:{15000 + k}",
                                   "sysid": k + 1,
                                   "home": [round(-30.0720 - 0.000072 * row, 6), -51.1200 + 0.000083 * place, 70]}
        if lowest < 40.0:
            vehicle["parameters"] = {"altitude_m": lowest + k}
        vehicles.append(vehicle)
    grid["vehicles"] = vehicles
    grid["separation"] = {"layer_m": 1, "horizontal_m": separation_m(n)}
    step = max(1, n // max(1, dropouts))
    faults: dict[str, list[str]] = {str(vehicles[k]["name"]): [f"battery:20@{35 + 5 * j}"]
                                    for j, k in enumerate(range(0, n, step)) if j < dropouts}
    return FleetWorld(7, 1, grid, {}, faults, [])


def flown_files(folder: Path) -> dict[str, bytes]:
    """Every tlog, flight log, summary and the coordinator's log of a run folder, the folder's own path taken out
    (the files name it) and the summaries' tick_ms (what a tick cost the machine: their one figure not simulated),
    as tests/executive/fleet/test_stepped_fleet.py compares them."""
    out = {}
    for path in sorted(folder.iterdir()):
        if path.suffix in (".tlog", ".jsonl") or path.name.endswith(".out.json") or path.name == "summary.json":
            data = path.read_bytes().replace(str(folder).encode(), b"DIR")
            out[path.name] = re.sub(rb'"tick_ms": \{[^}]*\}', b"", data)
    return out


def repeated(n: int, dropouts: int) -> str:
    """The large world flown twice, each in a child process with its own PYTHONHASHSEED; the files compared."""
    with tempfile.TemporaryDirectory(prefix="bench-fleet-repeat-") as tmp:
        area = big_area(Path(tmp))
        walls = []
        for k, hashes in enumerate(("1", "2")):
            run = str(Path(tmp) / "run")
            code = (f"import sys; from pathlib import Path; sys.path.insert(0, {str(ROOT)!r}); "
                    "from bench.fleet_stepped import big_world; "
                    "from executive.campaign.stepped_fleet import fly_fleet; "
                    f"fly_fleet(big_world({n}, {dropouts}, Path({str(area)!r})), Path({run!r}), 3600.0)")
            began = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True,
                           env=dict(os.environ, PYTHONHASHSEED=hashes))
            walls.append(time.perf_counter() - began)
            os.rename(Path(tmp) / "run", Path(tmp) / f"run{k}")
        first, second = flown_files(Path(tmp) / "run0"), flown_files(Path(tmp) / "run1")
        differ = sorted(name for name in set(first) | set(second) if first.get(name) != second.get(name))
        summary = json.loads((Path(tmp) / "run0" / "summary.json").read_text())
    size = sum(len(d) for d in first.values())
    verdict = ("the same byte for byte" if not differ else
               f"DIFFERENT: {len(differ)} files ({', '.join(differ[:8])}{', ...' if len(differ) > 8 else ''})")
    return (f"{n} vehicles flown twice ({walls[0]:.0f} s and {walls[1]:.0f} s wall, {summary['pois_flown']}/"
            f"{summary['pois_total']} flown): {len(first)} files, {size / 1e6:.1f} MB, {verdict}")


class Profiled:
    """cProfile over the whole mission: every actor is a greenlet of the thread that runs the scheduler."""

    def __enter__(self) -> Profiled:
        self.own = cProfile.Profile()
        self.own.enable()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.own.disable()

    def text(self, lines: int = 30) -> str:
        out = io.StringIO()
        pstats.Stats(self.own, stream=out).sort_stats("tottime").print_stats(lines)
        return out.getvalue()


class Sampled:
    """Where the process's one thread is, every ``every_s`` of the machine's time (a thread of its own reads the
    running greenlet's frames): the functions of the executive and the simulator found on those stacks, with the
    share of samples each was on (inclusive). Cheap enough for a 100-vehicle run, where cProfile is not."""

    def __init__(self, every_s: float = 0.005) -> None:
        import threading
        self.every_s = every_s
        self.counts: dict[str, int] = {}
        self.samples = 0
        self._main = threading.get_ident()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> Sampled:
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        while not self._stop.wait(self.every_s):
            frame = sys._current_frames().get(self._main)
            seen = set()
            while frame is not None:
                code = frame.f_code
                where = code.co_filename
                if "/executive/" in where or "/greenlet" in where:
                    seen.add(f"{where.split('/executive/')[-1]}:{code.co_name}")
                frame = frame.f_back
            self.samples += 1
            for name in seen:
                self.counts[name] = self.counts.get(name, 0) + 1

    def text(self, lines: int = 30) -> str:
        top = sorted(self.counts.items(), key=lambda kv: -kv[1])[:lines]
        return "\n".join(f"  {100 * c / max(1, self.samples):5.1f} %  {name}" for name, c in top)


PARTS: dict[str, float] = {}


def fly(world: Any, folder: Path, limit_s: float = 1800.0) -> tuple[dict[str, Any], float, float]:
    from executive.campaign.stepped_fleet import SteppedFleet
    cpu, wall = time.process_time(), time.perf_counter()
    fleet = SteppedFleet.for_world(world, folder, limit_s)
    fleet.scheduler.counts_cpu = True
    summary = fleet.fly()
    PARTS.clear()
    PARTS.update(fleet.cpu_s())
    return summary, time.process_time() - cpu, time.perf_counter() - wall


def small(runs: int, profile: bool, figures: list[Figure] | None = None) -> list[str]:
    out = []
    cpus, walls = [], []
    with tempfile.TemporaryDirectory(prefix="bench-fleet-stepped-") as tmp:
        for k in range(runs):
            if profile and k == runs - 1:
                with Profiled() as prof:
                    s, cpu, wall = fly(small_world(k + 1), Path(tmp) / f"m{k}")
                out.append(prof.text())
            else:
                s, cpu, wall = fly(small_world(k + 1), Path(tmp) / f"m{k}")
            cpus.append(cpu)
            walls.append(wall)
            out.append(f"3 vehicles, 6 PoIs: exit {s['exit_code']}, {s['pois_flown']}/{s['pois_total']} PoIs, "
                       f"{s['stepped']['simulated_s']:.0f} s simulated in {wall:.1f} s wall, {cpu:.2f} s CPU "
                       f"(the flights {PARTS['flights']:.2f}, the coordinator {PARTS['coordinator']:.2f})")
    if figures is not None:
        figures.append(Figure("fleet_stepped", "a three-vehicle mission, 6 PoIs: CPU", "bt-exec", seconds=list(cpus),
                              extra={"wall_s": walls}))
    cpus.sort()
    out.append(f"CPU per three-vehicle mission: median {cpus[len(cpus) // 2]:.2f} s (goal about 2.4 s: 500 in "
               f"10 min on 2 cores)")
    return out


def large(n: int, dropouts: int, sample: bool = False, figures: list[Figure] | None = None) -> str:
    from executive.fleet import allocation
    from executive.fleet import dropouts as drop_mod
    timings: dict[str, list[float]] = {"allocate": []}
    real = allocation.allocate

    def timed(*args: Any, **kwargs: Any) -> Any:
        began = time.process_time()
        try:
            return real(*args, **kwargs)
        finally:
            timings["allocate"].append(time.process_time() - began)
    allocation.allocate = timed
    from executive.fleet import coordinator
    coordinator.allocate = timed  # type: ignore[attr-defined]
    del drop_mod
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    try:
        with tempfile.TemporaryDirectory(prefix="bench-fleet-stepped-") as tmp:
            sampler = Sampled() if sample else None
            if sampler is not None:
                with sampler:
                    s, cpu, wall = fly(big_world(n, dropouts, big_area(Path(tmp))), Path(tmp) / "big", 3600.0)
            else:
                s, cpu, wall = fly(big_world(n, dropouts, big_area(Path(tmp))), Path(tmp) / "big", 3600.0)
    finally:
        allocation.allocate = real
        coordinator.allocate = real  # type: ignore[attr-defined]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    calls = s["stepped"]["api_calls"]
    per = [sum(c.values()) for c in calls.values()]
    sim_s = s["stepped"]["simulated_s"]
    re_s = s.get("dropout_to_accepted_s") or []
    times = timings["allocate"]
    reasons: dict[str, int] = {}
    for p in s["pois_uncovered"]:
        why = str(p["uncovered"]).split(":")[0][:60]
        reasons[why] = reasons.get(why, 0) + 1
    if figures is not None:
        figures.append(Figure("fleet_stepped", f"{n} vehicles, {s['pois_total']} points, {dropouts} drop-outs: CPU",
                              "bt-exec", seconds=[cpu],
                              extra={"simulated_s": sim_s, "wall_s": wall, "peak_rss_mb": peak / 1024,
                                     "coordinator_cpu_s": PARTS["coordinator"], "pois_flown": s["pois_flown"],
                                     "pois_uncovered": len(s["pois_uncovered"])}))
    return (f"{n} vehicles, survey of {s['pois_total']} points, {dropouts} battery drop-outs: exit {s['exit_code']}, "
            f"{s['pois_flown']}/{s['pois_total']} flown, {len(s['pois_uncovered'])} uncovered (each with its "
            f"reason), {len(s['reallocations'])} re-allocations\n"
            f"  {sim_s:.0f} s simulated in {wall:.0f} s wall, {cpu:.1f} s CPU (all vehicles and the coordinator); "
            f"peak RSS {peak / 1024:.0f} MB (was {rss / 1024:.0f} MB); the coordinator's CPU "
            f"{PARTS['coordinator']:.1f} s (its polls and jobs too), the flights' {PARTS['flights']:.1f} s\n"
            f"  API calls per vehicle: {min(per)} to {max(per)}, {sum(per) / len(per) / max(sim_s, 1):.1f} a "
            f"simulated second each; by route, first vehicle: {next(iter(calls.values()))}\n"
            f"  allocation CPU (allocate(); a survey's bands and their hand-over are not timed): "
            f"{', '.join(f'{t:.2f}' for t in times) or 'none'} s; drop-out to accepted (simulated) "
            f"{', '.join(f'{t:.2f}' for t in re_s) or 'none'} s\n"
            f"  uncovered by reason: {reasons or 'none'}\n"
            f"  separation (horizontal_m {separation_m(n)} m, transects {spacing_m(n)} m apart): "
            f"{_separation(s['separation'])}; exit {s['exit_code']}: "
            f"{', '.join(sorted({str(v['state']) for v in s['vehicles']}))}"
            + (f"\n  where the time went ({sampler.samples} samples, inclusive):\n{sampler.text()}" if sampler else ""))


def _separation(sep: dict[str, Any]) -> str:
    level = sep.get("closest_on_one_level")
    return (f"closest {sep['min_horizontal_m']} m horizontally"
            + (f", {level['horizontal_m']} m on one level" if level else ", none on one level")
            + f", {sep['pauses']} pauses ({sep.get('landing_waits', 0)} to land in turn)")


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    lines = ["fleet_stepped: fleet missions on the stepped clock, in one process"]
    figures: list[Figure] = []
    lines += small(1 if quick else runs, False, figures)
    if not quick:
        lines.append(large(10, 5, figures=figures))
    save("fleet_stepped", figures)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--sizes", default="", help="large fleets to fly, e.g. 10,25,50")
    p.add_argument("--dropouts", type=int, default=5)
    p.add_argument("--profile", action="store_true", help="cProfile the last small mission, every thread")
    p.add_argument("--no-small", action="store_true")
    p.add_argument("--repeat", action="store_true", help="fly each large fleet twice and compare its files")
    p.add_argument("--sample", action="store_true", help="sample where a large fleet's time goes")
    args = p.parse_args(argv)
    sys.path.insert(0, str(ROOT))
    if not args.no_small:
        print("\n".join(small(args.runs, args.profile)), flush=True)
    for n in [int(x) for x in args.sizes.split(",") if x]:
        print(repeated(n, args.dropouts) if args.repeat else large(n, args.dropouts, args.sample), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
