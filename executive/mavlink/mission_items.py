"""Mission items as MISSION_ITEM_INT carries them (what is kept of them: mission_storage)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

# A downloaded item may come back in the non-INT frame of the same kind
# (ArduPilot reports MAV_FRAME_GLOBAL_RELATIVE_ALT for an item sent as _INT).
_FRAME_KIND = {
    mavlink.MAV_FRAME_GLOBAL_INT: mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}

# Commands whose x/y/z are a position (the NAV_ range, MAV_CMD docs).

# Commands whose MISSION_ITEM_INT x/y are plain numbers, not degrees * 1e7: ArduPilot's
# AP_Mission::convert_MISSION_ITEM_to_MISSION_ITEM_INT passes these through unscaled.
RAW_XY_COMMANDS = frozenset({
    mavlink.MAV_CMD_DO_DIGICAM_CONTROL, mavlink.MAV_CMD_DO_DIGICAM_CONFIGURE,
    mavlink.MAV_CMD_NAV_ATTITUDE_TIME, mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
})
# Local frames: MISSION_ITEM_INT x/y are metres * 1e4 (MAVLink's MISSION_ITEM_INT field docs).
LOCAL_FRAMES = frozenset({
    mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_ENU, mavlink.MAV_FRAME_LOCAL_OFFSET_NED,
    mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED, mavlink.MAV_FRAME_BODY_FRD,
    mavlink.MAV_FRAME_LOCAL_FRD, mavlink.MAV_FRAME_LOCAL_FLU,
})
INT32_MAX = 2**31 - 1  # "NaN or INT32_MAX may be used ... to indicate optional/default values" (MISSION_ITEM_INT)


def xy_scale(command: int, frame: int) -> float:
    """How MISSION_ITEM_INT scales param5/6 of this command: 1e7 (degrees), 1e4 (local metres) or 1."""
    if command in RAW_XY_COMMANDS:
        return 1.0
    return 1e4 if frame in LOCAL_FRAMES else 1e7


def _to_int(value: float, scale: float) -> int:
    if math.isnan(value):
        return INT32_MAX
    return max(-INT32_MAX - 1, min(INT32_MAX, round(value * scale)))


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
    def params(self) -> tuple[float, float, float, float, float, float, float]:
        """param1..7 as a mission file writes them (param5/6 unscaled: degrees, metres or plain numbers)."""
        scale = xy_scale(self.command, self.frame)
        x = math.nan if self.x == INT32_MAX else self.x / scale
        y = math.nan if self.y == INT32_MAX else self.y / scale
        return (self.param1, self.param2, self.param3, self.param4, x, y, self.z)

    @classmethod
    def from_params(cls, command: int, frame: int, params: tuple[float, ...], **kw: Any) -> MissionItem:
        """From param1..7 as a mission file gives them (param5/6 in degrees for a global position)."""
        p1, p2, p3, p4, p5, p6, p7 = params
        scale = xy_scale(command, frame)
        return cls(command=command, frame=frame, param1=p1, param2=p2, param3=p3, param4=p4,
                   x=_to_int(p5, scale), y=_to_int(p6, scale), z=p7, **kw)

    @classmethod
    def at(cls, command: int, lat: float, lon: float, alt: float, **kw: Any) -> MissionItem:
        return cls(command=command, x=round(lat * 1e7), y=round(lon * 1e7), z=float(alt), **kw)

    def encode(self, mav: Any, target_system: int, target_component: int, seq: int, legacy: bool = False) -> Any:
        """The MISSION_ITEM_INT (or, for ``legacy``, MISSION_ITEM) for ``seq``."""
        if legacy:
            frame = _FRAME_KIND.get(self.frame, self.frame)
            _, _, _, _, x, y, _ = self.params
            return mav.mission_item_encode(
                target_system, target_component, seq, frame, self.command, self.current,
                self.autocontinue, self.param1, self.param2, self.param3, self.param4,
                x, y, self.z, self.mission_type)
        return mav.mission_item_int_encode(
            target_system, target_component, seq, self.frame, self.command, self.current,
            self.autocontinue, self.param1, self.param2, self.param3, self.param4,
            self.x, self.y, self.z, self.mission_type)

    @classmethod
    def from_message(cls, msg: Any) -> MissionItem:
        """From a MISSION_ITEM_INT or a legacy MISSION_ITEM (float degrees)."""
        if msg.get_type() == "MISSION_ITEM":
            scale = xy_scale(msg.command, msg.frame)
            x, y = _to_int(msg.x, scale), _to_int(msg.y, scale)
        else:
            x, y = msg.x, msg.y
        return cls(command=msg.command, frame=msg.frame, param1=msg.param1, param2=msg.param2,
                   param3=msg.param3, param4=msg.param4, x=x, y=y, z=msg.z,
                   current=msg.current, autocontinue=msg.autocontinue,
                   mission_type=getattr(msg, "mission_type", 0))


def home_placeholder(lat: float = 0.0, lon: float = 0.0, alt: float = 0.0) -> MissionItem:
    """The seq 0 item for ArduPilot, which keeps seq 0 for home and overwrites it."""
    return MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, alt, frame=mavlink.MAV_FRAME_GLOBAL)
