"""The simulated autopilot's own geofence: ArduCopter's AC_Fence and PX4's Geofence, from their parameters and
the polygons and circles uploaded with mission_type FENCE. A breach in flight switches to the parameter's
action once (until the vehicle is back inside); the rally points uploaded make RTL end at the nearest of them
and home.
"""

from __future__ import annotations

import math
from math import asin, cos, radians, sin, sqrt
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as M

from executive.sim.items import Item
from executive.sim.vehicle_model import VehicleModel

R = 6371008.8
INCLUSION = {M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION}
CIRCLES = {M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION}
AP_ACTION_MODE = {1: "RTL", 2: "LAND", 3: "RTL", 4: "LOITER", 5: "RTL"}  # 4: brake, held here as LOITER
PX4_ACTION_MODE = {2: "LOITER", 3: "RTL", 5: "LAND"}  # 1: a warning only; 4: terminate, not modelled


def _metres(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    return (math.radians(lon - lon0) * math.cos(math.radians(lat0)) * R, math.radians(lat - lat0) * R)


def _inside_polygon(lat: float, lon: float, vertices: list[tuple[float, float]]) -> bool:
    lat0, lon0 = vertices[0]
    px, py = _metres(lat, lon, lat0, lon0)
    pts = [_metres(a, b, lat0, lon0) for a, b in vertices]
    inside = False
    for (x1, y1), (x2, y2) in zip(pts, pts[1:] + pts[:1]):
        if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def zones(items: list[Item]) -> list[tuple[bool, str, Any]]:
    """(inclusion, "circle" | "polygon", (lat, lon, radius) | vertices) of the uploaded fence."""
    out: list[tuple[bool, str, Any]] = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command in CIRCLES:
            out.append((it.command in INCLUSION, "circle", (it.x / 1e7, it.y / 1e7, it.param1)))
            i += 1
            continue
        count = max(1, int(it.param1))
        run = [(v.x / 1e7, v.y / 1e7) for v in items[i:i + count] if v.command == it.command]
        out.append((it.command in INCLUSION, "polygon", run))
        i += len(run)
    return out


def _from_home(m: VehicleModel) -> float:
    home = m.home or (m.cfg.home_lat, m.cfg.home_lon, 0.0)
    lat, lat0 = m.lat, home[0]
    return 2 * R * asin(min(1.0, sqrt(
        sin(radians(lat - lat0) / 2) ** 2
        + cos(radians(lat0)) * cos(radians(lat)) * sin(radians(m.lon - home[1]) / 2) ** 2)))


def breach(m: VehicleModel, items: list[Item]) -> str | None:
    """What the vehicle breaks now, by this autopilot's parameters, or None."""
    p = m.params
    if m.is_px4:
        if not p.get("GF_ACTION"):
            return None
        if p.get("GF_MAX_VER_DIST") and m.alt > p["GF_MAX_VER_DIST"]:
            return "altitude"
        if p.get("GF_MAX_HOR_DIST") and _from_home(m) > p["GF_MAX_HOR_DIST"]:
            return "distance"
        polygons = True
    else:
        if not p.get("FENCE_ENABLE"):
            return None
        kinds = int(p.get("FENCE_TYPE", 0))
        if kinds & 1 and m.alt > p["FENCE_ALT_MAX"]:
            return "altitude"
        if kinds & 2 and _from_home(m) > p["FENCE_RADIUS"]:
            return "circle"
        polygons = bool(kinds & 4)
    if polygons:
        for inclusion, kind, shape in zones(items):
            if kind == "circle":
                lat, lon, radius = shape
                dx, dy = _metres(m.lat, m.lon, lat, lon)
                inside = math.hypot(dx, dy) <= radius
            else:
                inside = len(shape) >= 3 and _inside_polygon(m.lat, m.lon, shape)
            if inside != inclusion:
                return "polygon"
    return None


class FenceWatch:
    """Checks the fence every loop; one action per breach, as each autopilot's fence check does."""

    def __init__(self) -> None:
        self.breached: str | None = None

    def check(self, sim: Any) -> None:
        m: VehicleModel = sim.model
        if not m.armed or not m.flying:
            self.breached = None
            return
        what = breach(m, sim.server.stores.get(M.MAV_MISSION_TYPE_FENCE, []))
        if what is None:
            self.breached = None
            return
        if self.breached is not None:
            return
        self.breached = what
        action = int(m.params.get("GF_ACTION" if m.is_px4 else "FENCE_ACTION", 0))
        mode = (PX4_ACTION_MODE if m.is_px4 else AP_ACTION_MODE).get(action)
        m.event("fence_breach", kind=what, action=action)
        sim.text("Geofence violated" if m.is_px4 else "Fence Breached", M.MAV_SEVERITY_CRITICAL)
        if mode is not None and m.mode not in (mode, "LAND"):
            m.set_mode(mode)


def landing_places(items: list[Item]) -> list[tuple[float, float]]:
    return [(it.x / 1e7, it.y / 1e7) for it in items]
