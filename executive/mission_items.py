"""Mission items as MISSION_ITEM_INT carries them, and how to compare them."""

from __future__ import annotations

import struct
from dataclasses import dataclass, replace

import executive  # noqa: F401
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


def _f32(v: float) -> float:
    return struct.unpack("<f", struct.pack("<f", v))[0]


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
    def at(cls, command: int, lat: float, lon: float, alt: float, **kw) -> "MissionItem":
        return cls(command=command, x=round(lat * 1e7), y=round(lon * 1e7), z=float(alt), **kw)

    def encode(self, mav, target_system: int, target_component: int, seq: int, legacy: bool = False):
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
    def from_message(cls, msg) -> "MissionItem":
        """From a MISSION_ITEM_INT or a legacy MISSION_ITEM (float degrees)."""
        if msg.get_type() == "MISSION_ITEM":
            x, y = round(msg.x * 1e7), round(msg.y * 1e7)
        else:
            x, y = msg.x, msg.y
        return cls(command=msg.command, frame=msg.frame, param1=msg.param1, param2=msg.param2,
                   param3=msg.param3, param4=msg.param4, x=x, y=y, z=msg.z,
                   current=msg.current, autocontinue=msg.autocontinue,
                   mission_type=getattr(msg, "mission_type", 0))

    def as_stored(self) -> "MissionItem":
        """What survives a round trip through an autopilot, for comparison."""
        return replace(self, frame=_FRAME_KIND.get(self.frame, self.frame), current=0,
                       z=round(_f32(self.z), 2))

    def same_as(self, other: "MissionItem") -> bool:
        """Equal as an autopilot stores it: command, frame kind, position.

        Parameters are not compared: ArduPilot keeps only some of them per
        command (a NAV_WAYPOINT's hold time is whole seconds, NAV_TAKEOFF
        drops pitch), so a faithful store would still "differ".
        """
        a, b = self.as_stored(), other.as_stored()
        if a.command != b.command or a.frame != b.frame:
            return False
        if not self.is_nav:
            return True
        return a.x == b.x and a.y == b.y and abs(a.z - b.z) <= 0.01


def home_placeholder(lat: float = 0.0, lon: float = 0.0, alt: float = 0.0) -> MissionItem:
    """The seq 0 item for ArduPilot, which keeps seq 0 for home and overwrites it."""
    return MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, lat, lon, alt, frame=mavlink.MAV_FRAME_GLOBAL)


def compare_missions(sent: list[MissionItem], got: list[MissionItem], home_slot: bool) -> str | None:
    """None when ``got`` (downloaded) matches ``sent``; else what differs.

    With ``home_slot`` (ArduPilot) seq 0 is the autopilot's home and is not compared.
    """
    if len(sent) != len(got):
        return f"autopilot holds {len(got)} items, {len(sent)} were sent"
    start = 1 if home_slot else 0
    for seq in range(start, len(sent)):
        if not sent[seq].same_as(got[seq]):
            return f"item {seq} differs: sent cmd {sent[seq].command}, holds cmd {got[seq].command}"
    return None
