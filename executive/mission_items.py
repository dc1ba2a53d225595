"""Mission items as MISSION_ITEM_INT carries them (what is kept of them: mission_storage)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pymavlink import mavutil

mavlink = mavutil.mavlink

# A downloaded item may come back in the non-INT frame of the same kind
# (ArduPilot reports MAV_FRAME_GLOBAL_RELATIVE_ALT for an item sent as _INT).
_FRAME_KIND = {
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}

# Commands whose x/y/z are a position (the NAV_ range, MAV_CMD docs).
_NAV_MAX = 95


@dataclass(frozen=True)
class MissionItem:
    """One MISSION_ITEM_INT: x/y are degrees * 1e7, z is metres (in ``frame``)."""

    command: int
    frame: int = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    current: int = 0
    autocontinue: int = 1
    mission_type: int = mavlink.MAV_MISSION_TYPE_MISSION

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7

    @property
    def is_nav(self) -> bool:
        return self.command <= _NAV_MAX

    @classmethod
    def at(cls, command: int, lat: float, lon: float, alt: float, **kw: Any) -> "MissionItem":
        return cls(command=command, x=round(lat * 1e7), y=round(lon * 1e7), z=float(alt), **kw)

    def encode(self, mav: Any, target_system: int, target_component: int, seq: int, legacy: bool = False) -> Any:
        """The MISSION_ITEM_INT (or, for ``legacy``, MISSION_ITEM) for ``seq``."""
        if legacy:
            frame = _FRAME_KIND.get(self.frame, self.frame)
            return mav.mission_item_encode(
                target_system, target_component, seq, frame, self.command, self.current,
                self.autocontinue, self.param1, self.param2, self.param3, self.param4,
                self.x / 1e7, self.y / 1e7, self.z, self.mission_type)
        return mav.mission_item_int_encode(
            target_system, target_component, seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x, self.y, self.z, self.mission_type)

    @classmethod
    def from_message(cls, msg: Any) -> "MissionItem":
        """From a MISSION_ITEM_INT or a legacy MISSION_ITEM (float degrees)."""
        if msg.get_type() == "MISSION_ITEM":
            x, y = round(msg.x * 1e7), round(msg.y * 1e7)
        else:
            x, y = msg.x, msg.y
        return cls(command=msg.command, frame=msg.frame, param1=msg.param1, param2=msg.param2,
                   param3=msg.param3, param4=msg.param4, x=x, y=y, z=msg.z,
                   current=msg.current, autocontinue=msg.autocontinue,
                   mission_type=getattr(msg, "mission_type", 0))


def home_placeholder(lat: float = 0.0, lon: float = 0.0, alt: float = 0.0) -> MissionItem:
    """The seq 0 item for ArduPilot, which keeps seq 0 for home and overwrites it."""
    return MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, alt, frame=mavlink.MAV_FRAME_GLOBAL)
