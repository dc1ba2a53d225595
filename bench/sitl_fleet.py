"""Fleet missions with drop-outs against real autopilots: ``python -m bench.sitl_fleet [--missions N] [--seed S]
[--px4]``, one SITL per vehicle (executive.campaign.sitl_fleet), the worlds drawn here by hand.

Each mission: three vehicles (``--px4``: two ArduCopters and a PX4) with homes 8 m apart, six PoIs 60-260 m from
home, and one drop-out at a random moment 30-90 s of the vehicles' time after the release (a battery forced low,
a link outage past the executive's link timeout, a pilot taking LOITER, the executive killed with -9, or its API
silent past lost_after_s); one mission in three a second drop-out within 5 s of the first, one in five the
coordinator killed and attached again. What each mission took (wall seconds, from the SITLs' start to the last
one stopped) and what held, from its run folder:

- ``accounted``: every PoI flown by a vehicle or uncovered with a reason;
- ``once``: no PoI flown twice by the coordinator's count;
- ``on_ground``: every autopilot disarmed at the end, by its own HEARTBEAT (sitl-faults.jsonl);
- ``home``: every vehicle that completed landed at its own home.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import time
from pathlib import Path
from typing import Any

from executive.campaign.fleet_world import FleetFault, FleetWorld

ROOT = Path(__file__).resolve().parents[1]
HOME = (-30.0722, -51.1200, 10.0)
NAMES = ("alpha", "bravo", "charlie")
RELEASE_S = 45.0  # an ArduCopter's seconds from boot to the release: its EKF on GPS at about 40
DROPOUTS = ("battery", "outage", "pilot", "executive_killed", "api_silent")


def _poi(draw: random.Random) -> dict[str, float]:
    r, bearing = draw.uniform(60, 260), draw.uniform(0, 2 * math.pi)
    return {"lat": HOME[0] + math.degrees(r * math.cos(bearing) / 6371000.0),
            "lon": HOME[1] + math.degrees(r * math.sin(bearing) / (6371000.0 * math.cos(math.radians(HOME[0]))))}


def hand_world(seed: int, number: int, px4: bool = False) -> FleetWorld:
    """Mission ``number`` of ``seed``: the same world wherever it is drawn."""
    from executive.fleet.simulated import simulated_homes
    draw = random.Random(seed * 1_000_003 + number)
    homes = simulated_homes(len(NAMES), HOME)
    doc = {"name": f"SITL fleet {seed}/{number}", "mission": str(ROOT / "missions" / "survey.yaml"),
           "vehicles": [{"name": n, "connection": "tcp:127.0.0.1:5760", "sysid": k + 1, "home": list(h)}
                        for k, (n, h) in enumerate(zip(NAMES, homes))],
           "work": [_poi(draw) for _ in range(6)], "allocation": {"objective": "makespan", "time_limit_s": 1},
           "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10}
    personalities = {n: ("px4" if px4 and n == NAMES[-1] else "ardupilot") for n in NAMES}
    sim: dict[str, list[str]] = {n: [] for n in NAMES}
    fleet: list[FleetFault] = []
    victims = draw.sample(NAMES, 2)
    at = draw.uniform(30, 90)
    for k, victim in enumerate(victims[:2 if draw.random() < 1 / 3 else 1]):
        kind = draw.choice(DROPOUTS)
        t = round(at + k * draw.uniform(0, 5), 1)  # the fleet's faults: from the release
        boot_t = round(t + RELEASE_S, 1)  # a vehicle's: from its autopilot's boot
        if personalities[victim] == "px4" and kind in ("outage",):
            kind = "battery"
        if kind == "battery":
            sim[victim].append(f"battery:20@{boot_t}")
        elif kind == "outage":  # wall seconds on SITL's relay: past the mission's link timeout
            sim[victim].append(f"outage:{draw.randint(8, 15)}@{boot_t}")
        elif kind == "pilot":
            sim[victim].append(f"mode:LOITER@{boot_t}")
        elif kind == "executive_killed":
            fleet.append(FleetFault("executive_killed", t, victim))
        else:
            fleet.append(FleetFault("api_silent", t, victim, float(draw.randint(12, 20))))
    if draw.random() < 0.2:
        fleet.append(FleetFault("coordinator_restart", round(draw.uniform(20, 100), 1), None, 3.0))
    return FleetWorld(seed, number, doc, personalities, {n: f for n, f in sim.items() if f}, fleet)


def verdict(folder: Path, summary: dict[str, Any]) -> dict[str, Any]:
    words: list[dict[str, Any]] = []
    for line in (folder / "sitl-faults.jsonl").read_text().splitlines():
        e = json.loads(line)
        if e.get("event") == "autopilots_at_end":
            words = e["vehicles"]
    pois = summary.get("pois") or []
    vehicles = summary.get("vehicles") or []
    return {"accounted": bool(pois) and all(p["flown_by"] or p["uncovered"] for p in pois),
            "once": all(p["times_flown"] <= 1 for p in pois),
            "on_ground": bool(words) and all(w.get("armed") is False for w in words),
            "home": all(v["landed_at"] == "home" for v in vehicles if v["state"] == "completed")}


def main() -> None:
    from executive.campaign.sitl_fleet import SitlFleetTarget
    p = argparse.ArgumentParser(prog="python -m bench.sitl_fleet")
    p.add_argument("--missions", type=int, default=10)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--px4", action="store_true", help="two ArduCopters and a PX4")
    p.add_argument("-o", "--output", default="sitl-fleet")
    args = p.parse_args()
    out = Path(args.output)
    target = SitlFleetTarget()
    rows = []
    begun = time.monotonic()
    for n in range(1, args.missions + 1):
        world = hand_world(args.seed, n, args.px4)
        load = os.getloadavg()[0]
        t = time.monotonic()
        summary = target.fly_fleet(world, out / f"{n:04d}", 1800)
        wall = time.monotonic() - t
        row = {"mission": n, "wall_s": round(wall, 1), "load": round(load, 1), "exit_code": summary.get("exit_code"),
               "faults": {**world.sim_faults, "fleet": [f"{f.kind}:{f.vehicle}@{f.at_s}" for f in world.fleet_faults]},
               "dropouts": [r["dropped"] for r in summary.get("reallocations") or []],
               "accepted_s": summary.get("dropout_to_accepted_s"),
               "min_separation_m": (summary.get("separation") or {}).get("min_horizontal_m"),
               "rules": verdict(out / f"{n:04d}", summary)}
        rows.append(row)
        print(json.dumps(row), flush=True)
    total = time.monotonic() - begun
    print(json.dumps({"missions": len(rows), "total_s": round(total, 1),
                      "held": {rule: sum(r["rules"][rule] for r in rows) for rule in rows[0]["rules"]}}))


if __name__ == "__main__":
    main()
