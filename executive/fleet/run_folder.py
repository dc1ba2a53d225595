"""The coordinator's run folder (what a coordinator started again attaches from) and the fleet page's document.

``coordinator.json`` holds the PoIs, the plan, each vehicle's PoIs by the numbers its run gave them and what it
reached, the re-allocations and the separation's counts; ``executives.json`` each executive (executives.py).
"""

from __future__ import annotations

import json
import time
from typing import TYPE_CHECKING, Any

from executive.fleet import executives as ex_mod
from executive.fleet.vehicles import FLYING, READY, STARTING, VehicleTrack
from executive.mission.types import Poi

if TYPE_CHECKING:
    from executive.fleet.coordinator import Coordinator

STATE_FILE = "coordinator.json"
FIRST_STATE_S = 5.0  # on attaching: how long to wait for each executive's first answer


def poi_record(p: Poi) -> dict[str, Any]:
    return {"lat": p.lat, "lon": p.lon, "alt": p.alt, "hold_s": p.hold_s, "photo": p.photo, "name": p.name}


def save(self: "Coordinator") -> None:
    """The plan and what the coordinator knows, into the run folder (executives.json, coordinator.json)."""
    data = {"fleet": str(self.fleet.path), "speedup": self.speedup, "pois": [poi_record(p) for p in self.pois],
            "homes": self.homes, "plan": self.plan, "released_at": self.released_at,
            "tracks": [t.as_record() for t in self.tracks],
            "reallocations": [r.as_json() for r in self.reallocations],
            "uncovered": {str(i): why for i, why in self.uncovered.items()},
            "separation": {"pauses": self.watch.pauses, "min_horizontal_m": self.watch.min_horizontal_m,
                           "min_at": self.watch.min_at, "held": self.watch.held}}
    ex_mod.write_record(self.folder, [t.executive for t in self.tracks if t.executive is not None],
                        {"fleet": str(self.fleet.path)})
    tmp = self.folder / (STATE_FILE + ".tmp")
    tmp.write_text(json.dumps(data, default=str))
    tmp.replace(self.folder / STATE_FILE)

def restore(self: "Coordinator") -> None:
    """A coordinator started again on a run folder: the plan and the vehicles as the last one left them."""
    data = json.loads((self.folder / STATE_FILE).read_text())
    executives, _ = ex_mod.read_record(self.folder)
    by_name = {e.name: e for e in executives}
    self.pois = [Poi(**p) for p in data["pois"]]
    self.homes = {k: (float(v[0]), float(v[1])) for k, v in data["homes"].items()}
    self.plan, self.released_at = data["plan"], data["released_at"]
    self.speedup = float(data.get("speedup", self.speedup))  # the flights' clock: the first coordinator's
    self.uncovered = {int(i): why for i, why in data["uncovered"].items()}
    sep = data["separation"]
    self.watch.pauses, self.watch.min_horizontal_m, self.watch.min_at = (
        sep["pauses"], sep["min_horizontal_m"], sep["min_at"])
    self.watch.held = dict(sep["held"])
    for v, record in zip(self.fleet.vehicles, data["tracks"]):
        t = VehicleTrack(v.name, v.index, by_name.get(v.name))
        t.restore(record)
        if t.status in (READY, STARTING):
            t.status = FLYING if self.released_at else t.status
        if t.executive is not None:
            t.last_ok = time.monotonic()  # lost_after_s counts from now
        self.tracks.append(t)
    self.log.write("attach", f"attached to {sum(t.executive is not None for t in self.tracks)} executives "
                   f"of {self.folder}", reallocations_before=len(data["reallocations"]))
    self.earlier = data["reallocations"]
    for t in self.tracks:
        t.start_polling()
    # Each vehicle's state once before anything is decided: a drop-out seen first is planned over the
    # others from where they are, not from nothing.
    end = time.monotonic() + FIRST_STATE_S
    while time.monotonic() < end and any(t.first_ok is None and t.executive is not None
                                         and t.executive.alive() is not False for t in self.tracks):
        time.sleep(0.05)

def document(self: "Coordinator") -> dict[str, Any]:
    """What the fleet's live page draws (FLEET.md): every vehicle, its route, track and state, and the
    events."""
    from executive.fleet.view import colour  # aiohttp's: imported only when the page is served
    vehicles = []
    for t in self.tracks:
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
            "pois": [{"n": i + 1, "lat": self.pois[i].lat, "lon": self.pois[i].lon, "reached": i in t.reached}
                     for i in t.assigned if 0 <= i < len(self.pois)]})
    return {"name": self.fleet.name, "time": round(time.time(), 3), "vehicles": vehicles,
            "events": [{"time": e["time"], "kind": e["kind"], "message": e["message"]}
                       for e in self.log.events]}

