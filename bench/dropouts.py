"""Real drop-outs, from the event to every survivor's accepted change (p50/p99/max per fleet size).

Each trial is a `bt-exec fleet FLEET.yaml --sim N` flight at speed-up 1: the real coordinator, one real executive
per vehicle (``bt-exec run --sim``, its simulated autopilot in its own process), homes 40 m apart (released at
once), the survey's ten PoIs. Drop-outs are injected as a user does: ``--sim-fault K:battery_low@T``,
``K:battery_critical@T``, ``K:gps_lost@T``, or the vehicle's executive killed (SIGKILL) T seconds after the release.

- **The event**: the first ``EMERGENCY`` event in that vehicle's own flight log (its ``time``), or the moment of
  the kill; the coordinator's log (``coordinator.jsonl``) is on the same clock (both ``time.time()``).
- **Accepted**: the coordinator's ``reallocation`` line for that vehicle, written once every survivor asked has
  answered. A drop-out none took (all uncovered) is counted apart, not in the figure.
- A trial ends once each of its drop-outs has its re-allocation (or the trial's time is up): the coordinator is
  interrupted (SIGINT: it leaves the vehicles flying) and every executive ended (SIGTERM, its simulator with it).

Also split per drop-out: detection (event to the coordinator's ``dropout`` line), and from there the coordinator's
own ``accepted_s``, its solve and the longest send. Trials run ``side_by_side`` at once (2 cores).
"""

from __future__ import annotations

import json
import math
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from bench.common import Figure, save

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("alpha", "bravo", "charlie", "delta", "echo", "foxtrot", "golf", "hotel", "india", "juliet")
KINDS = ("battery_low", "battery_critical", "gps_lost", "kill")


@dataclass
class Drop:
    vehicle: int  # 1..N
    kind: str  # one of KINDS
    at_s: float  # the simulator's clock (--sim-fault), or seconds after the release (kill)
    event: float | None = None  # time.time()
    seen: float | None = None  # the coordinator's dropout line
    accepted: float | None = None  # its reallocation line
    record: dict[str, Any] = field(default_factory=dict)
    idle: bool = False  # the allocation gave it nothing

    @property
    def name(self) -> str:
        return NAMES[self.vehicle - 1]


def work(folder: Path, n: int) -> dict[str, Any]:
    """The survey's ten PoIs (missions/path.poi) for up to five vehicles; for more, three PoIs a vehicle drawn
    30 to 250 m from the survey's home (seeded), so that survivors still have PoIs ahead when one drops out."""
    if n <= 5:
        return {"file": str(ROOT / "missions" / "path.poi"), "format": "float64"}
    from executive.sim.vehicle_model import Config
    rng = random.Random(f"dropouts-{n}")
    rows = ["lat,lon"]
    east = 111_320 * math.cos(math.radians(Config.home_lat))  # metres a degree of longitude
    for _ in range(3 * n):
        r_m, bearing = rng.uniform(30, 250), rng.uniform(0, 2 * math.pi)
        rows.append(f"{Config.home_lat + r_m * math.cos(bearing) / 111_320:.7f},"
                    f"{Config.home_lon + r_m * math.sin(bearing) / east:.7f}")
    path = folder / "work.csv"
    path.write_text("\n".join(rows) + "\n")
    return {"file": str(path), "format": "csv"}


def fleet_file(folder: Path, n: int) -> Path:
    doc = {"name": "bench drop-outs", "mission": str(ROOT / "missions" / "survey.yaml"),
           "vehicles": [{"name": NAMES[k], "connection": "udpin:127.0.0.1:14550", "sysid": k + 1,
                         "parameters": {"endurance_min": 120}} for k in range(n)],
           "work": work(folder, n), "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10}
    path = folder / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def plan_trials(sizes: list[int], trials: int, per_trial: dict[int, int], window: tuple[float, float],
                seed: int = 33) -> list[tuple[int, list[Drop]]]:
    """Each size's trials, their drop-outs: distinct vehicles, kinds in turn, times drawn within ``window``."""
    rng = random.Random(seed)
    out, k = [], 0
    for n in sizes:
        for _ in range(trials):
            drops = []
            for v in rng.sample(range(1, n + 1), min(per_trial.get(n, 1), n - 1)):
                drops.append(Drop(v, KINDS[k % len(KINDS)], round(rng.uniform(*window), 1)))
                k += 1
            out.append((n, drops))
    return out


def _lines(path: Path) -> list[dict[str, Any]]:
    try:
        text = path.read_text()
    except OSError:
        return []
    out = []
    for line in text.splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            continue  # a line being written
    return out


def _emergency_time(flight_log: Path) -> float | None:
    for record in _lines(flight_log):
        for e in record.get("events") or ():
            if e.get("logger") == "emergency" and str(e.get("message", "")).startswith("EMERGENCY"):
                return float(e["time"])
    return None


def trial(n: int, drops: list[Drop], folder: Path, speedup: float = 1.0, limit_s: float = 240.0) -> list[str]:
    """One fleet flight with ``drops``; fills each Drop's times in; notes of what went wrong."""
    notes: list[str] = []
    faults = [f"--sim-fault={d.vehicle}:{d.kind}@{d.at_s:g}" for d in drops if d.kind != "kill"]
    out = folder / "run"
    cmd = [sys.executable, "-m", "executive.cli", "fleet", str(fleet_file(folder, n)), "--sim", str(n),
           "--sim-spacing", "40", "--speedup", f"{speedup:g}", "--out", str(out), *faults]
    with open(folder / "coordinator.err", "w") as err:
        coordinator = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err, cwd=ROOT)
    log = out / "coordinator.jsonl"
    released: float | None = None
    end = time.time() + limit_s
    try:
        while time.time() < end and coordinator.poll() is None:
            events = _lines(log)
            if released is None:
                released = next((e["time"] for e in events if e.get("kind") == "release"), None)
                routes = next((e.get("routes") or {} for e in events if e.get("kind") == "allocation"), None)
                for d in drops:  # the allocation gave it nothing: it never flies, it cannot drop out
                    if routes is not None and not routes.get(d.name) and not d.idle:
                        d.idle = True
                        notes.append(f"{n} vehicles, {d.name} {d.kind}@{d.at_s:g}: not measured, the allocation "
                                     f"gave it no PoI")
            for d in drops:
                if d.kind == "kill" and d.event is None and released is not None and \
                        time.time() >= released + d.at_s / speedup:
                    pid = _pid(out, d.name)
                    if pid is not None:
                        d.event = time.time()
                        os.kill(pid, signal.SIGKILL)
                if d.seen is None:
                    d.seen = next((e["time"] for e in events if e.get("kind") == "dropout"
                                   and e.get("vehicle") == d.name), None)
                if d.accepted is None:
                    r = next((e for e in events if e.get("kind") == "reallocation" and e.get("dropped") == d.name),
                             None)
                    if r is not None:
                        d.accepted, d.record = r["time"], r
            if all(d.accepted is not None or d.idle for d in drops):
                break
            time.sleep(0.2)
    finally:
        for d in drops:
            if d.kind != "kill":
                d.event = _emergency_time(out / f"{d.name}.flight.jsonl")
        _end(coordinator, out)
    for d in drops:
        if d.accepted is None and not d.idle:
            notes.append(f"{n} vehicles, {d.name} {d.kind}@{d.at_s:g}: no re-allocation within {limit_s:.0f} s"
                         + ("" if d.seen else " (no drop-out seen)"))
    return notes


def _pid(out: Path, name: str) -> int | None:
    try:
        record = json.loads((out / "executives.json").read_text())
    except (OSError, ValueError):
        return None
    return next((e.get("pid") for e in record.get("executives") or () if e.get("name") == name), None)


def _end(coordinator: subprocess.Popen[bytes], out: Path) -> None:
    """The coordinator interrupted (the vehicles fly on without it), then every executive ended."""
    if coordinator.poll() is None:
        coordinator.send_signal(signal.SIGINT)
        try:
            coordinator.wait(15)
        except subprocess.TimeoutExpired:
            coordinator.kill()
            coordinator.wait()
    try:
        pids = [e["pid"] for e in json.loads((out / "executives.json").read_text())["executives"] if e.get("pid")]
    except (OSError, ValueError, KeyError):
        pids = []
    for sig, wait_s in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 2.0)):
        for pid in pids:
            try:
                os.kill(pid, sig)
            except OSError:
                pass
        end = time.time() + wait_s
        while time.time() < end and any(_alive(p) for p in pids):
            time.sleep(0.2)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def measure(plan: list[tuple[int, list[Drop]]], side_by_side: int, speedup: float = 1.0,
            limit_s: float = 240.0, keep: Path | None = None) -> list[str]:
    notes: list[str] = []
    todo = list(enumerate(plan))
    lock = threading.Lock()

    def worker() -> None:
        while True:
            with lock:
                if not todo:
                    return
                k, (n, drops) = todo.pop(0)
            with tempfile.TemporaryDirectory(prefix=f"bench-dropouts-{k}-") as d:
                got = trial(n, drops, Path(d), speedup, limit_s)
                if keep is not None:  # the run folder but its tlogs, to read where a long one's time went
                    shutil.copytree(Path(d) / "run", keep / f"trial-{k + 1}", ignore=shutil.ignore_patterns("*.tlog"),
                                    dirs_exist_ok=True)
            with lock:
                notes.extend(got)
                print(f"  trial {k + 1}/{len(plan)}: {n} vehicles: " + ", ".join(
                    f"{x.name} {x.kind} {_fmt(x)}" for x in drops), flush=True)

    threads = [threading.Thread(target=worker) for _ in range(side_by_side)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return notes


def _fmt(d: Drop) -> str:
    if d.event is None or d.accepted is None:
        return "not measured"
    return f"{d.accepted - d.event:.2f} s"


def _each(d: Drop) -> dict[str, Any]:
    """One drop-out, its time split: detection, the coordinator's own accepted_s, solve, each send."""
    out: dict[str, Any] = {"vehicle": d.name, "kind": d.kind, "at_s": d.at_s, "seconds": _fmt(d)}
    if d.event is not None and d.seen is not None:
        out["detection_s"] = round(d.seen - d.event, 3)
    if d.record:
        out.update(accepted_s=d.record.get("accepted_s"), solve_s=d.record.get("solve_s"),
                   sent=[(s.get("vehicle"), round(s.get("seconds", 0.0), 3), s.get("accepted"), s.get("again"))
                         for s in d.record.get("sent") or ()],
                   uncovered=len(d.record.get("uncovered") or ()))
    return out


def p99(values: list[float]) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, math.ceil(0.99 * len(ordered)) - 1)]


def breakdown(drops: list[Drop]) -> dict[str, Any]:
    """Where the time went, medians and worst: detection, the coordinator's accepted_s, its solve, the longest
    send."""
    def stats(xs: list[float]) -> list[float]:
        return [round(statistics.median(xs), 2), round(max(xs), 2)] if xs else []
    done = [d for d in drops if d.event is not None and d.seen is not None and d.accepted is not None]
    sends = [max((s.get("seconds", 0.0) for s in d.record.get("sent") or ()), default=0.0) for d in done]
    return {"detection_s": stats([d.seen - d.event for d in done if d.seen is not None and d.event is not None]),
            "coordinator_accepted_s": stats([float(d.record.get("accepted_s", 0.0)) for d in done]),
            "solve_s": stats([float(d.record.get("solve_s", 0.0)) for d in done]),
            "longest_send_s": stats(sends)}


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None,
        sizes: tuple[int, ...] = (3, 5), trials: int = 10, side_by_side: int = 2, keep: Path | None = None) -> str:
    if quick:  # that it still runs, not the figure
        plan = [(2, [Drop(2, "battery_low", 70.0)])]
        speedup, side_by_side = 10.0, 1
    else:
        plan = plan_trials(list(sizes), trials, {3: 2, 5: 3, 10: 4}, (55.0, 95.0))
        speedup = 1.0
    notes = measure(plan, side_by_side, speedup, 60.0 if quick else 240.0, keep)
    figures, lines = [], []
    for n in sorted({n for n, _ in plan}):
        drops = [d for m, ds in plan if m == n for d in ds]
        measured = [d for d in drops if d.event is not None and d.accepted is not None]
        taken = [d for d in measured if any(s.get("accepted") for s in d.record.get("sent") or ())]
        times = [d.accepted - d.event for d in taken if d.accepted is not None and d.event is not None]
        split = breakdown(taken)
        figures.append(Figure("dropouts", f"{n} vehicles, simulator at speed-up {speedup:g}, real drop-outs "
                              f"(battery_low, battery_critical, gps_lost, executive killed)", "coordinator",
                              times, extra={"dropouts": len(drops), "taken": len(taken), **split,
                                            "each": [_each(d) for d in drops]}))
        if times:
            lines.append(f"{n} vehicles: {len(times)} of {len(drops)} drop-outs taken by the survivors: "
                         f"p50 {statistics.median(times):.2f} s, p99 {p99(times):.2f} s, max {max(times):.2f} s; "
                         f"detection {split['detection_s']}, coordinator {split['coordinator_accepted_s']}, "
                         f"solve {split['solve_s']}, longest send {split['longest_send_s']} (median, max)")
        else:
            lines.append(f"{n} vehicles: none measured")
    save("dropouts", figures, notes=notes)
    return "drop-out event -> every survivor's accepted change:\n  " + "\n  ".join(lines + notes)


if __name__ == "__main__":
    import argparse
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--sizes", default="3,5", help="fleet sizes, comma-separated")
    p.add_argument("--trials", type=int, default=10, help="trials per size")
    p.add_argument("--side-by-side", type=int, default=2, help="trials run at once")
    p.add_argument("--keep", metavar="DIR", help="keep each trial's run folder (but its tlogs) there")
    a = p.parse_args()
    print(run(sizes=tuple(int(x) for x in a.sizes.split(",")), trials=a.trials, side_by_side=a.side_by_side,
              keep=Path(a.keep) if a.keep else None))
