"""A mission item as the simulated autopilot stores it."""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

NAV_RTL = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
DO_JUMP = mavlink2.MAV_CMD_DO_JUMP
NAV_LAST = 95  # MAV_CMD_NAV_LAST: NAV commands are numbered up to here


@dataclass
class Item:
    """A stored mission item, as MISSION_ITEM_INT fields."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int = 0


def without_position(command: int) -> bool:
    """DO_ and CONDITION_ items, and RTL: nothing to fly to (DO_JUMP is flow, not an action)."""
    return bool((command > NAV_LAST and command != DO_JUMP) or command == NAV_RTL)
