"""The coordinator's run folder (what a coordinator started again attaches from) and the fleet page's document.

``coordinator.json`` holds the PoIs, the plan, each vehicle's PoIs by the numbers its run gave them and what it
reached, the re-allocations and the separation's counts; ``executives.json`` each executive (executives.py).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Protocol

from executive.fleet import executives as ex_mod
from executive.fleet import runtime
from executive.fleet.dropouts import Reallocation
from executive.fleet.file import Fleet
from executive.fleet.fleet_log import FleetLog
from executive.fleet.separation import SeparationWatch
from executive.fleet.silent import SilentVehicles, unheard
from executive.fleet.vehicles import FLYING, READY, STARTING, VehicleTrack
from executive.mission.types import Poi
from executive.schema.clock import monotonic, wall

STATE_FILE = "coordinator.json"
FIRST_STATE_S = 5.0  # on attaching: how long to wait for each executive's first answer


class CoordinatorState(Protocol):
    """What the run folder keeps of a coordinator (executive.fleet.coordinator.Coordinator), and the page draws."""

    fleet: Fleet
    folder: Path
    speedup: float
    log: FleetLog
    pois: list[Poi]
    tracks: list[VehicleTrack]
    homes: dict[str, tuple[float, float]]
    watch: SeparationWatch
    silent: SilentVehicles
    mission_first: dict[str, tuple[float | None, float | None]]  # its (autopilot clock, charge) as its mission flew
    plan: dict[str, Any]
    reallocations: list[Reallocation]
    earlier: list[dict[str, Any]]  # an earlier coordinator's re-allocations (--attach)
    uncovered: dict[int, str]
    released_at: float | None


def poi_record(p: Poi) -> dict[str, Any]:
    """A PoI as executives.json keeps it: with a survey's camera and runs, for a band handed over after an attach."""
    return {"lat": p.lat, "lon": p.lon, "alt": p.alt, "hold_s": p.hold_s, "photo": p.photo, "name": p.name,
            "trigger_m": p.trigger_m, "in_run": p.in_run}


def save(c: CoordinatorState) -> None:
    """The plan and what the coordinator knows, into the run folder (executives.json, coordinator.json)."""
    data = {"fleet": str(c.fleet.path), "speedup": c.speedup, "pois": [poi_record(p) for p in c.pois],
            "homes": c.homes, "plan": c.plan, "released_at": c.released_at,
            "tracks": None,  # encoded by each track (record_json)
            "reallocations": [r.as_json() for r in c.reallocations],
            "takeoffs_waiting": list(getattr(getattr(c, "takeoffs", None), "waiting", ())),
            # Each vehicle's autopilot clock and charge when its mission was first seen flying: what its pack has
            # shown since, for a coordinator attached later as for this one (Coordinator._route_in_flight).
            "mission_first": {k: list(v) for k, v in c.mission_first.items()},
            "uncovered": {str(i): why for i, why in c.uncovered.items()},
            "separation": {"pauses": c.watch.pauses, "min_horizontal_m": c.watch.min_horizontal_m,
                           "min_at": c.watch.min_at, "held": c.watch.held, "landing": sorted(c.watch.landing),
                           "landing_waits": c.watch.landing_waits, "closest_level": c.watch.closest_level,
                           "closest_level_home": c.watch.closest_level_home}}
    ex_mod.write_record(c.folder, [t.executive for t in c.tracks if t.executive is not None],
                        {"fleet": str(c.fleet.path)})
    tracks = "[" + ", ".join(t.record_json() for t in c.tracks) + "]"
    text = "{" + ", ".join(f"{json.dumps(k)}: " + (tracks if k == "tracks" else json.dumps(v, default=str))
                           for k, v in data.items()) + "}"  # json.dumps(data, default=str), as it was
    runtime.write_whole(c.folder / STATE_FILE, text)


def restore(c: CoordinatorState) -> None:
    """A coordinator started again on a run folder: the plan and the vehicles as the last one left them."""
    data = json.loads((c.folder / STATE_FILE).read_text())
    executives, _ = ex_mod.read_record(c.folder)
    by_name = {e.name: e for e in executives}
    c.pois = [Poi(**p) for p in data["pois"]]
    c.homes = {k: (float(v[0]), float(v[1])) for k, v in data["homes"].items()}
    c.plan, c.released_at = data["plan"], data["released_at"]
    c.speedup = float(data.get("speedup", c.speedup))  # the flights' clock: the first coordinator's
    c.uncovered = {int(i): why for i, why in data["uncovered"].items()}
    c.mission_first.update({k: (v[0], v[1]) for k, v in (data.get("mission_first") or {}).items()})
    sep = data["separation"]
    c.watch.pauses, c.watch.min_horizontal_m, c.watch.min_at = (
        sep["pauses"], sep["min_horizontal_m"], sep["min_at"])
    c.watch.held = dict(sep["held"])
    c.watch.landing, c.watch.landing_waits = set(sep.get("landing") or ()), int(sep.get("landing_waits") or 0)
    c.watch.closest_level, c.watch.closest_level_home = sep.get("closest_level"), sep.get("closest_level_home")
    for v, record in zip(c.fleet.vehicles, data["tracks"]):
        t = VehicleTrack(v.name, v.index, by_name.get(v.name))
        t.restore(record)
        if t.status in (READY, STARTING) and t.name not in (data.get("takeoffs_waiting") or ()):
            t.status = FLYING if c.released_at else t.status
        if t.executive is not None:
            t.last_ok = monotonic()  # lost_after_s counts from now
        c.tracks.append(t)
    c.log.write("attach", f"attached to {sum(t.executive is not None for t in c.tracks)} executives "
                   f"of {c.folder}", reallocations_before=len(data["reallocations"]))
    c.earlier = data["reallocations"]
    for t in c.tracks:
        t.start_polling()
    # Each vehicle's state once before anything is decided: a drop-out seen first is planned over the
    # others from where they are, not from nothing.
    end = monotonic() + FIRST_STATE_S
    while monotonic() < end and any(t.first_ok is None and t.executive is not None
                                         and t.executive.alive() is not False for t in c.tracks):
        runtime.sleep(0.05)


def _predicted(c: CoordinatorState, t: VehicleTrack, now: float) -> dict[str, Any] | None:
    """A silent vehicle where its dead reckoning puts it now (executive.fleet.reckoning): its position, how far
    from it it may be (``spread_m``), how long ago it was last heard, and whether it is presumed in the air."""
    r = c.silent.reckonings.get(t.name)
    p = r.at(now) if r is not None and unheard(t, now) else None
    if r is None or p is None:
        return None
    return {"position": [round(p.lat, 7), round(p.lon, 7)], "spread_m": round(p.spread_m, 1),
            "heard_s": round(now - r.since, 1), "airborne": p.airborne}


def document(c: CoordinatorState) -> dict[str, Any]:
    """What the fleet's live page draws (FLEET.md): every vehicle, its route, track and state, and the
    events."""
    from executive.fleet.view import colour  # aiohttp's: imported only when the page is served
    vehicles, now = [], monotonic()
    for t in c.tracks:
        tel = t.telemetry() or {}
        plan = (t.state or {}).get("plan") or {}
        position = [tel["lat_deg"], tel["lon_deg"], tel.get("alt_rel_m")] \
            if tel.get("lat_deg") is not None else None
        page = t.executive.url + "/" if t.executive is not None and t.executive.url.startswith("http") \
            else None
        vehicles.append({
            "name": t.name, "color": colour(t.index), "state": t.status, "reason": t.reason,
            "page": page, "position": position, "route": plan.get("route") or [],
            "track": list(t.track),
            "pois": [{"n": i + 1, "lat": c.pois[i].lat, "lon": c.pois[i].lon, "reached": i in t.reached}
                     for i in t.assigned if 0 <= i < len(c.pois)],
            "predicted": _predicted(c, t, now)})
    return {"name": c.fleet.name, "time": round(wall(), 3), "vehicles": vehicles,
            "events": [{"time": e["time"], "kind": e["kind"], "message": e["message"]}
                       for e in c.log.events]}

