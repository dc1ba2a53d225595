"""The fleet summary: each PoI and who flew it (or why nobody did), each vehicle's result, the makespan planned
and flown against one vehicle alone, the re-allocations, and the closest two vehicles came."""

from __future__ import annotations

from typing import Any

from executive.fleet.vehicles import IDLE, UNREACHABLE
from executive.mission.geodesy import distance_m

EXIT_ALL_DONE, EXIT_SOMETHING_LEFT, EXIT_BAD_INPUT, EXIT_NO_VEHICLE = 0, 1, 2, 3


def fleet_summary(c: Any) -> dict[str, Any]:
    """``c``: a Coordinator whose flight has ended (or a restored one)."""
    pois = []
    for i, p in enumerate(c.pois):
        by = [t.name for t in c.tracks if i in t.reached]
        why = None if by else c.uncovered.get(i) or "not reached"
        pois.append({"n": i + 1, "lat": p.lat, "lon": p.lon, "name": p.name, "flown_by": by[0] if by else None,
                     "times_flown": len(by), "uncovered": why})
    vehicles = []
    for t in c.tracks:
        result = t.result or {}
        tel = t.telemetry() or {}
        off = None
        own = t.flown_s(c.released_at, c.ended_at) if c.released_at is not None else None
        if tel.get("lat_deg") is not None and tel.get("home_lat_deg") is not None:
            off = round(distance_m(tel["lat_deg"], tel["lon_deg"], tel["home_lat_deg"], tel["home_lon_deg"]), 1)
        vehicles.append({"name": t.name, "state": t.status, "result": result.get("result"),
                         "exit_code": t.exit_code, "reason": t.reason, "pois_given": len(t.assigned),
                         "pois_reached": len(t.reached), "landed_at": result.get("landed_at"),
                         "landed_from_home_m": off,  # its last position known
                         "duration_s": result.get("duration_s"),
                         "flown_s": None if own is None else round(own, 1),  # on its autopilot's clock
                         "flight_log": t.executive.log if t.executive is not None else None})
    flown, clock = None, None
    if c.released_at is not None:
        # On the vehicles' own clocks (their autopilots' seconds since boot): SITL at a speed-up, or under load,
        # runs its own seconds, not the wall's times the speed-up asked for.
        clocks = [v["flown_s"] for v in vehicles if v["flown_s"] is not None]
        if clocks:
            flown, clock = max(clocks), "autopilot"
        elif c.ended_at is not None:
            flown, clock = round((c.ended_at - c.released_at) * c.speedup, 1), "wall"
    reallocations = [*c.earlier, *(r.as_json() for r in c.reallocations)]
    accepted = sorted(r["accepted_s"] for r in reallocations if r["left"])
    covered = all(p["flown_by"] for p in pois)
    flying = [v for v in vehicles if v["state"] not in (IDLE,)]
    completed = all(v["exit_code"] == 0 for v in flying)
    if flying and all(v["state"] == UNREACHABLE for v in flying):
        code = EXIT_NO_VEHICLE
    else:
        code = EXIT_ALL_DONE if covered and completed else EXIT_SOMETHING_LEFT
    return {
        "fleet": c.fleet.name, "exit_code": code,
        "result": "completed" if code == 0 else "incomplete",
        "pois_total": len(pois), "pois_flown": sum(1 for p in pois if p["flown_by"]),
        "pois_uncovered": [p for p in pois if not p["flown_by"]],
        "pois": pois, "vehicles": vehicles,
        "makespan": {"planned_s": c.plan.get("makespan_s"), "flown_s": flown, "flown_clock": clock,
                     "single_vehicle_s": c.plan.get("single_vehicle_s")},
        "allocation": c.plan, "reallocations": reallocations,
        "dropout_to_accepted_s": accepted,
        "separation": {"min_horizontal_m": None if c.watch.min_horizontal_m is None
                       else round(c.watch.min_horizontal_m, 1), "closest": c.watch.min_at,
                       "pauses": c.watch.pauses, "landing_waits": c.watch.landing_waits,
                       "closest_on_one_level": c.watch.closest_level,
                       "closest_on_one_level_way_home": c.watch.closest_level_home},
        "folder": str(c.folder),
    }


def summary_lines(s: dict[str, Any]) -> list[str]:
    out = [f"{s['fleet']}: {s['result']}, {s['pois_flown']}/{s['pois_total']} PoIs flown "
           f"(exit {s['exit_code']})"]
    for v in s["vehicles"]:
        out.append(f"  {v['name']}: {v['state']}" + (f" ({v['result']}, exit {v['exit_code']})" if v['result']
                                                     else "")
                   + f", {v['pois_reached']}/{v['pois_given']} PoIs" + (f": {v['reason']}" if v['reason'] else "")
                   + (f"; landed at {v['landed_at']}" if v["landed_at"] else ""))
    m = s["makespan"]
    out.append(f"  makespan: planned {m['planned_s']} s, flown {m['flown_s']} s; one vehicle alone "
               f"{m['single_vehicle_s']} s")
    for r in s["reallocations"]:
        taken = ", ".join(f"{x['vehicle']} {len(x['pois'])}" + ("" if x["accepted"] else " refused")
                          for x in r["sent"])
        out.append(f"  re-allocation: {r['dropped']} ({r['reason']}): {len(r['left'])} PoIs -> {taken or 'none'}"
                   f", accepted in {r['accepted_s']:.2f} s")
        if r.get("possibly_twice"):  # a silent drop-out, presumed to fly them on (executive.fleet.silent)
            out.append(f"    possibly flown twice ({r['dropped']} unheard, presumed flying its route on): "
                       + ", ".join(f"PoI {x['poi'] + 1} by {x['by']} (its pass predicted {x['pass_s']:.0f} s after)"
                                   for x in r["possibly_twice"]))
    for p in s["pois_uncovered"]:
        out.append(f"  PoI {p['n']} not flown: {p['uncovered']}")
    sep = s["separation"]
    level = sep.get("closest_on_one_level")
    out.append(f"  separation: closest {sep['min_horizontal_m']} m horizontally"
               + (f", {level['horizontal_m']} m on one level ({' and '.join(level['vehicles'])})" if level else "")
               + f", {sep['pauses']} pauses ({sep.get('landing_waits', 0)} to land in turn)")
    out.append(f"  run folder: {s['folder']}")
    return out
