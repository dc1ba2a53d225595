"""The geofence and rally points a mission flies with: one set of shapes for the executive's own guard and for
the autopilot (MAVLink's mission protocol with mission_type FENCE and RALLY, and the fence parameters).

The rule is the stricter of ArduPilot's and PX4's: the vehicle must be inside every inclusion shape and outside
every exclusion shape, within ``max_distance_m`` of home and under ``max_altitude_m`` above it (each 0: off).
Distances are on a local flat projection around each shape, close enough for fences of a few kilometres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.mission_items import MissionItem
from executive.mission.geodesy import distance_m

# MAVLink's development dialect: a circle around home (ArduPilot's HomeCircleInclusionFence autotest).
FENCE_HOME_CIRCLE = getattr(mavlink, "MAV_CMD_NAV_FENCE_HOME_CIRCLE_INCLUSION", 5005)
EARTH_RADIUS_M = 6371008.8


class AutopilotFence(StrEnum):
    """What the executive may do to the autopilot's own fence (the mission's ``autopilot_fence``)."""

    ENABLE = "enable"  # upload the fence and rally points, and set the fence parameters
    UPLOAD = "upload"  # upload them, leave the parameters alone, refuse to fly if the autopilot's fence is off
    OFF = "off"  # leave the autopilot's fence and rally points as they are


class FenceAction(StrEnum):
    """What the autopilot does on a breach (ArduPilot FENCE_ACTION, PX4 GF_ACTION)."""

    RTL = "rtl"
    LAND = "land"
    HOLD = "hold"  # ArduPilot: brake, or land where it cannot
    REPORT = "report"  # a warning only


@dataclass(frozen=True)
class FenceShape:
    """One geofence shape: a polygon (vertices in order) or a circle."""

    inclusion: bool
    vertices: tuple[tuple[float, float], ...] = ()
    center: tuple[float, float] | None = None
    radius_m: float = 0.0
    where: str = field(default="", compare=False)
    around_home: bool = False  # a circle whose centre is home, wherever home is

    @property
    def kind(self) -> str:
        return "circle" if self.center is not None or self.around_home else "polygon"

    @property
    def label(self) -> str:
        role = "inclusion" if self.inclusion else "exclusion"
        if self.kind == "circle":
            return f"{role} circle of {self.radius_m:g} m" + (" around home" if self.around_home else "")
        return f"{role} polygon of {len(self.vertices)} vertices"

    def contains(self, lat: float, lon: float, home: tuple[float, float] | None = None) -> bool | None:
        """Whether (lat, lon) is inside the shape (None: a circle around a home not known yet)."""
        if self.kind == "circle":
            centre = home if self.around_home else self.center
            if centre is None:
                return None
            return distance_m(centre[0], centre[1], lat, lon) <= self.radius_m
        return _in_polygon(lat, lon, self.vertices)

    def mission_items(self) -> list[MissionItem]:
        """As MAV_MISSION_TYPE_FENCE items: one per polygon vertex (param1: the vertex count), or the circle."""
        fence = mavlink.MAV_MISSION_TYPE_FENCE
        if self.around_home:
            return [MissionItem(FENCE_HOME_CIRCLE, frame=mavlink.MAV_FRAME_GLOBAL, param1=self.radius_m,
                                mission_type=fence)]
        if self.center is not None:
            cmd = (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION if self.inclusion
                   else mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
            return [MissionItem.at(cmd, *self.center, 0.0, frame=mavlink.MAV_FRAME_GLOBAL_INT,
                                   param1=self.radius_m, mission_type=fence)]
        cmd = (mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION if self.inclusion
               else mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
        return [MissionItem.at(cmd, lat, lon, 0.0, frame=mavlink.MAV_FRAME_GLOBAL_INT,
                               param1=len(self.vertices), mission_type=fence) for lat, lon in self.vertices]


@dataclass(frozen=True)
class RallyPoint:
    """A place the autopilot's RTL may land at instead of home; ``alt_m`` above home."""

    lat: float
    lon: float
    alt_m: float
    where: str = field(default="", compare=False)

    def mission_item(self) -> MissionItem:
        # Frame 3 (GLOBAL_RELATIVE_ALT), as QGroundControl sends a rally point: ArduCopter and PX4 1.17 both land
        # there on RTL; PX4's RTL refuses 6 (GLOBAL_RELATIVE_ALT_INT), "RTL: unsupported MAV_FRAME".
        return MissionItem.at(mavlink.MAV_CMD_NAV_RALLY_POINT, self.lat, self.lon, self.alt_m,
                              frame=mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                              mission_type=mavlink.MAV_MISSION_TYPE_RALLY)


@dataclass(frozen=True)
class Geofence:
    """The mission's fence: shapes, the circle around home, the ceiling, and the rally points."""

    shapes: tuple[FenceShape, ...] = ()
    max_distance_m: float = 0.0  # 0: no circle around home
    max_altitude_m: float = 0.0  # 0: no ceiling
    rally: tuple[RallyPoint, ...] = ()
    action: FenceAction = FenceAction.RTL

    @property
    def defined(self) -> bool:
        return bool(self.shapes or self.max_distance_m or self.max_altitude_m)

    def fence_items(self) -> list[MissionItem]:
        return [item for shape in self.shapes for item in shape.mission_items()]

    def rally_items(self) -> list[MissionItem]:
        return [point.mission_item() for point in self.rally]

    def outside(self, lat: float, lon: float, home: tuple[float, float] | None) -> str | None:
        """Why (lat, lon) breaks the horizontal fence, or None."""
        if self.max_distance_m and home is not None:
            d = distance_m(home[0], home[1], lat, lon)
            if d > self.max_distance_m:
                return f"{d:.0f} m from home > {self.max_distance_m:g} m"
        for shape in self.shapes:
            inside = shape.contains(lat, lon, home)
            if inside is None or inside == shape.inclusion:
                continue
            where = f" ({shape.where})" if shape.where else ""
            return (f"outside the {shape.label}{where}" if shape.inclusion
                    else f"inside the {shape.label}{where}")
        return None

    def landing_places(self, home: tuple[float, float]) -> list[tuple[float, float]]:
        """Where the autopilot's RTL may end: home and every rally point."""
        return [home, *((p.lat, p.lon) for p in self.rally)]

    def as_json(self) -> dict[str, Any]:
        """The shapes and rally points to draw (the live view's map, the flight log's header)."""
        return {"shapes": [{"kind": s.kind, "inclusion": s.inclusion, "label": s.label,
                            "vertices": [list(v) for v in s.vertices], "center": list(s.center) if s.center else None,
                            "radius_m": s.radius_m, "around_home": s.around_home} for s in self.shapes],
                "max_distance_m": self.max_distance_m, "max_altitude_m": self.max_altitude_m,
                "rally": [[p.lat, p.lon, p.alt_m] for p in self.rally]}

    def summary(self) -> dict[str, object]:
        return {"shapes": [s.label for s in self.shapes], "max_distance_m": self.max_distance_m,
                "max_altitude_m": self.max_altitude_m, "rally_points": len(self.rally), "action": str(self.action)}


def local_xy(lat: float, lon: float, lat0: float, lon0: float) -> tuple[float, float]:
    """(east, north) metres of (lat, lon) from (lat0, lon0) on a flat projection."""
    return (math.radians(lon - lon0) * math.cos(math.radians(lat0)) * EARTH_RADIUS_M,
            math.radians(lat - lat0) * EARTH_RADIUS_M)


def _in_polygon(lat: float, lon: float, vertices: tuple[tuple[float, float], ...]) -> bool:
    """Even-odd ray casting in local metres around the first vertex."""
    lat0, lon0 = vertices[0]
    px, py = local_xy(lat, lon, lat0, lon0)
    pts = [local_xy(a, b, lat0, lon0) for a, b in vertices]
    inside = False
    for (x1, y1), (x2, y2) in zip(pts, pts[1:] + pts[:1]):
        if (y1 > py) != (y2 > py):
            x_cross = x1 + (py - y1) * (x2 - x1) / (y2 - y1)
            if px < x_cross:
                inside = not inside
    return inside
