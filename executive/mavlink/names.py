"""Names of MAVLink enum values for logs and messages, total over whatever arrives off the wire.

A value this dialect does not define (a newer firmware's MAV_RESULT, a corrupted or spoofed frame on an
unsigned link) prints as its number: naming a value never raises.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink


def enum_name(enum: str, value: object, prefix: str | None = None) -> str:
    """``enum_name("MAV_RESULT", 4)`` is ``FAILED``; an unknown value is its number (``"17"``)."""
    entry = mavlink.enums.get(enum, {}).get(value) if isinstance(value, int) else None
    if entry is None:
        return str(value)
    name: str = entry.name
    return name.removeprefix(f"{enum}_" if prefix is None else prefix)


def command_name(command: object) -> str:
    return enum_name("MAV_CMD", command)


def frame_name(frame: object) -> str:
    return enum_name("MAV_FRAME", frame)


def mav_result_name(result: object) -> str:
    return enum_name("MAV_RESULT", result)


def mission_result_name(result: object) -> str:
    return enum_name("MAV_MISSION_RESULT", result, "MAV_MISSION_")


def state_name(state: object) -> str:
    return enum_name("MAV_STATE", state)
