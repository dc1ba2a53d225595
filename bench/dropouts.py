"""A drop-out's PoIs re-planned over the vehicles still flying, to their accepted missions (p50/p99).

Two vehicles fly the survey on their own simulators at speed-up 1 (``bt-exec run --sim`` each, started and
released by the coordinator as ``bt-exec fleet`` does). Then, again and again, the PoIs of a vehicle that
dropped out (one new PoI each time, within 250 m of home) go through the coordinator's re-plan: the allocation
over the two from where they are with their charge now, and the API's add PoIs, which checks, plans, uploads and
answers in flight. The time is from the drop-out decided to the last survivor's ``accepted``; what detecting it
adds is the API's polling, 0.25 s at most.
"""

from __future__ import annotations

import math
import random
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from bench.common import Figure, save

ROOT = Path(__file__).resolve().parents[1]


def _fleet_file(folder: Path) -> Path:
    doc = {"name": "bench drop-outs", "mission": str(ROOT / "missions" / "survey.yaml"),
           "vehicles": [{"name": n, "connection": f"udpin:127.0.0.1:{14570 + k}",
                         "parameters": {"hold_s": 60, "endurance_min": 120, "max_added_pois": 200}}
                        for k, n in enumerate(("alpha", "bravo"))],
           "work": {"file": str(ROOT / "missions" / "path.poi"), "format": "float64"},
           "separation": {"layer_m": 5, "horizontal_m": 15}}
    path = folder / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def measure(n: int, folder: Path, speedup: float = 1.0) -> tuple[list[float], list[str]]:
    from executive.fleet.allocation import allocate
    from executive.fleet.coordinator import REPLAN_TIME_LIMIT_S, Coordinator, _mission_flying
    from executive.fleet.dropouts import reallocate, start_of
    from executive.fleet.executives import start_executive
    from executive.fleet.file import load_fleet
    from executive.fleet.simulated import simulated_runs
    from executive.fleet.vehicles import VehicleTrack
    from executive.mission.types import Poi
    from executive.sim.vehicle_model import Config
    fleet = load_fleet(_fleet_file(folder))
    home = (Config.home_lat, Config.home_lon, Config.home_alt_msl)
    # Homes 40 m apart, beyond horizontal_m: both released at once (homes closer take off in turn, which the
    # coordinator's own loop runs, not this bench).
    sims = simulated_runs(2, [], home, ["ardupilot"], speedup, fleet.mission.geofence, spacing_m=40.0)
    homes: dict[str, tuple[float, float]] = {}
    for k, v in enumerate(fleet.vehicles):
        at = sims[k][1].split("=", 1)[1].split(",")
        homes[v.name] = (float(at[0]), float(at[1]))
    c = Coordinator(fleet, folder, speedup)
    c.allocate_work(list(fleet.work.load().pois), homes)
    index = {v.name: k for k, v in enumerate(fleet.vehicles)}

    def launch(v, route):  # type: ignore[no-untyped-def]
        doc = fleet.mission_document(v, [c.pois[i] for i in route])
        return start_executive(v.name, doc, Path(doc["tree"]), folder, None, sims[index[v.name]])

    c.launch(launch)
    notes: list[str] = []
    times: list[float] = []
    solve: list[float] = []
    rounds: list[int] = []
    try:
        if c.wait_ready(120):
            return [], ["an executive could not be reached"]
        c.release()
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and not all(
                (t.telemetry() or {}).get("armed") and _mission_flying(t) for t in c.tracks):
            time.sleep(0.2)
        rng = random.Random(7)
        routes = {v.name: v.route_parameters() for v in fleet.vehicles}
        for k in range(n):
            r_m, bearing = rng.uniform(30, 250), rng.uniform(0, 2 * math.pi)
            lat = home[0] + r_m * math.cos(bearing) / 111_320
            lon = home[1] + r_m * math.sin(bearing) / (111_320 * math.cos(math.radians(home[0])))
            c.pois.append(Poi(lat, lon, hold_s=0.0))
            ghost = VehicleTrack("dropped", 99, None, numbers=[len(c.pois) - 1], assigned=[len(c.pois) - 1])
            survivors = [t for t in c.tracks if (t.telemetry() or {}).get("armed") and _mission_flying(t)]
            r = reallocate(ghost, "bench", time.monotonic(), survivors,
                           lambda s: start_of(s, routes[s.name], homes[s.name], c.pois), c.pois, allocate,
                           fleet.objective, min(fleet.time_limit_s, REPLAN_TIME_LIMIT_S))
            if r.sent and not r.uncovered:
                times.append(r.accepted_s)
                solve.append(r.solve_s)
                rounds.append(len(r.sent))
                _skip_again(c.tracks, len(c.pois) - 1)
            else:
                notes.append(f"drop-out {k + 1} not accepted: " + "; ".join(why for _, why in r.uncovered))
            time.sleep(1.0)
    finally:
        for t in c.tracks:
            if t.executive is not None:
                try:
                    t.executive.client().abort("land", wait_s=5)
                except Exception:
                    pass
        end = time.monotonic() + 120
        while time.monotonic() < end and any(t.executive is not None and t.executive.alive() for t in c.tracks):
            time.sleep(0.5)
        for t in c.tracks:
            t.stop_polling()
            if t.executive is not None and t.executive.alive():
                from executive.fleet.executives import stop
                stop(t.executive)
        c.close()
    if solve:
        notes.append(f"of which the allocation: median {statistics.median(solve):.3f} s, max {max(solve):.3f} s; "
                     f"{sum(n > 1 for n in rounds)} re-plans asked a second vehicle after a refusal")
    return times, notes


def _skip_again(tracks: list[Any], index: int) -> None:
    """The PoI just taken is left out again (POST skip), so that the survivors' missions do not grow drop-out
    after drop-out until their packs refuse (what the bench measures is the re-plan, not a longer flight)."""
    for t in tracks:
        if index in t.numbers and t.executive is not None:
            try:
                t.executive.client().skip(t.numbers.index(index) + 1, wait_s=10)
            except Exception:
                pass


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    n, speedup = (3, 10.0) if quick else (50, 1.0)  # quick: that it still runs, not the figure
    with tempfile.TemporaryDirectory(prefix="bench-dropouts-") as d:
        times, notes = measure(n, Path(d), speedup)
    figure = Figure("dropouts", f"{n} drop-outs over 2 vehicles, simulator at speed-up {speedup:g}", "coordinator",
                    times)
    save("dropouts", [figure], notes=notes)
    if not times:
        return "drop-outs: none measured: " + "; ".join(notes)
    ordered = sorted(times)
    p99 = ordered[min(len(ordered) - 1, math.ceil(0.99 * len(ordered)) - 1)]
    return (f"drop-out -> the survivors' accepted missions, {len(times)} of {n} re-plans accepted: "
            f"p50 {statistics.median(times):.2f} s, p99 {p99:.2f} s, max {max(times):.2f} s"
            + "".join(f"\n  {note}" for note in notes))
