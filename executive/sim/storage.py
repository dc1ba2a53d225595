"""How the simulated ArduCopter stores a mission item, in ArduPilot's own terms.

ArduPilot converts every MISSION_ITEM_INT into a compact ``Mission_Command``
(AP_Mission::mavlink_int_to_mission_cmd) and rebuilds the message from it on
download (mission_cmd_to_mavlink_int), so what reads back is what fitted in
the C fields. Here each supported command lists where its params go and the
C type of each slot; a command not listed is refused with
MAV_MISSION_UNSUPPORTED, as ArduPilot's ``default:`` branch does.

This is the simulator's own description; the executive has its own
(executive/autopilots/storage.py) and both are held to ArduCopter SITL by
tests/sitl/test_differential.py.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as M

from executive.sim.items import Item

# Slot types: how a float param survives being assigned to that C field.
U8, U16, I16, I8, FLOAT = "uint8_t", "uint16_t", "int16_t", "int8_t", "float"
LOCATION_ALT_MAX_M = 83000


def float32(v: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", v))[0])


def _c_int(v: float, bits: int, signed: bool) -> int:
    """C's float -> integer conversion: toward zero, then wrapped to the type's width."""
    if not math.isfinite(v):
        return 0
    n = int(v)
    n &= (1 << bits) - 1
    if signed and n >= 1 << (bits - 1):
        n -= 1 << bits
    return n


def _slot(ctype: str, v: float) -> float:
    if ctype == FLOAT:
        return float32(v)
    bits, signed = {U8: (8, False), U16: (16, False), I16: (16, True), I8: (8, True)}[ctype]
    return float(_c_int(v, bits, signed))


# command: (has a location, {param number: slot type}, special)
# Params not named read back 0. Seen in AP_Mission.cpp (4.1) and on SITL.
COMMANDS: dict[int, tuple[bool, dict[int, str], str]] = {
    M.MAV_CMD_NAV_WAYPOINT: (True, {1: U16}, ""),            # Copter keeps only the delay
    M.MAV_CMD_NAV_LOITER_UNLIM: (True, {}, "radius3"),
    M.MAV_CMD_NAV_LOITER_TURNS: (True, {1: U8}, "turns"),
    M.MAV_CMD_NAV_LOITER_TIME: (True, {1: U16}, "time"),
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: (False, {}, ""),
    M.MAV_CMD_NAV_LAND: (True, {1: U16}, "land"),
    M.MAV_CMD_NAV_TAKEOFF: (True, {1: U16}, ""),
    M.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT: (True, {1: U16}, ""),
    M.MAV_CMD_NAV_LOITER_TO_ALT: (True, {}, "radius2"),
    M.MAV_CMD_NAV_SPLINE_WAYPOINT: (True, {1: U16}, ""),
    M.MAV_CMD_NAV_GUIDED_ENABLE: (False, {1: U16}, ""),
    M.MAV_CMD_NAV_DELAY: (False, {1: FLOAT, 2: I8, 3: I8, 4: I8}, ""),
    M.MAV_CMD_NAV_PAYLOAD_PLACE: (True, {}, "descent_cm"),
    M.MAV_CMD_CONDITION_DELAY: (False, {1: FLOAT}, ""),
    M.MAV_CMD_CONDITION_DISTANCE: (False, {1: FLOAT}, ""),
    M.MAV_CMD_CONDITION_YAW: (False, {1: FLOAT, 2: FLOAT, 3: I8, 4: U8}, ""),
    M.MAV_CMD_DO_SET_MODE: (False, {1: U16}, ""),
    M.MAV_CMD_DO_JUMP: (False, {1: U16, 2: I16}, ""),
    M.MAV_CMD_DO_CHANGE_SPEED: (False, {1: U8, 2: FLOAT, 3: I8}, ""),
    M.MAV_CMD_DO_SET_HOME: (True, {1: U16}, ""),
    M.MAV_CMD_DO_SET_RELAY: (False, {1: U8, 2: U8}, ""),
    M.MAV_CMD_DO_REPEAT_RELAY: (False, {1: U8, 2: I16, 3: FLOAT}, ""),
    M.MAV_CMD_DO_SET_SERVO: (False, {1: U8, 2: U16}, ""),
    M.MAV_CMD_DO_REPEAT_SERVO: (False, {1: U8, 2: U16, 3: I16, 4: FLOAT}, ""),
    M.MAV_CMD_DO_LAND_START: (True, {}, ""),
    M.MAV_CMD_DO_SET_ROI: (True, {1: U16}, ""),
    M.MAV_CMD_DO_DIGICAM_CONFIGURE: (False, {1: U8, 2: U16, 3: FLOAT, 4: U16}, "digicam_configure"),
    M.MAV_CMD_DO_DIGICAM_CONTROL: (False, {1: U8, 2: I8, 3: I8, 4: U8}, "digicam_control"),
    M.MAV_CMD_DO_MOUNT_CONTROL: (False, {1: FLOAT, 2: FLOAT, 3: FLOAT}, ""),
    M.MAV_CMD_DO_SET_CAM_TRIGG_DIST: (False, {1: FLOAT, 3: U8}, ""),  # measured on SITL: param3 (trigger) kept
    M.MAV_CMD_DO_FENCE_ENABLE: (False, {1: U16}, ""),
    M.MAV_CMD_DO_PARACHUTE: (False, {1: U16}, ""),
    M.MAV_CMD_DO_GRIPPER: (False, {1: U8, 2: U8}, ""),
    M.MAV_CMD_DO_AUTOTUNE_ENABLE: (False, {1: U16}, ""),
    M.MAV_CMD_DO_GUIDED_LIMITS: (False, {1: U16, 2: FLOAT, 3: FLOAT, 4: FLOAT}, ""),
    M.MAV_CMD_DO_WINCH: (False, {1: U8, 2: U8, 3: FLOAT, 4: FLOAT}, ""),
}

_RELATIVE = {M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}
_ABSOLUTE = {M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_MISSION}
_TERRAIN = {M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT}


def store(msg_fields: dict[str, Any], seq: int, mission_type: int) -> tuple[int, Item | None]:
    """(MAV_MISSION_RESULT, the item as it will read back) for one received item."""
    cmd = msg_fields["command"]
    entry = COMMANDS.get(cmd)
    if entry is None:
        return M.MAV_MISSION_UNSUPPORTED, None
    located, slots, special = entry
    p = [msg_fields["param1"], msg_fields["param2"], msg_fields["param3"], msg_fields["param4"]]
    out = [0.0, 0.0, 0.0, 0.0]
    for n, ctype in slots.items():
        out[n - 1] = _slot(ctype, p[n - 1])
    x = y = 0
    z = 0.0
    frame = M.MAV_FRAME_GLOBAL
    if special == "radius3":      # radius in p1 (uint16), its sign in loiter_ccw
        out[2] = float(_c_int(abs(p[2]), 16, False)) * (-1 if p[2] < 0 else 1)
    elif special == "radius2":
        out[1] = float(_c_int(abs(p[1]), 16, False)) * (-1 if p[1] < 0 else 1)
        out[3] = 1.0 if p[3] > 0 else 0.0
    elif special == "turns":      # turns in the low byte, radius in the high byte of p1
        out[2] = float(_c_int(abs(p[2]), 8, False)) * (-1 if p[2] < 0 else 1)
        out[3] = 1.0 if p[3] > 0 else 0.0
    elif special == "time":
        out[2] = -1.0 if p[2] < 0 else 1.0
        out[3] = 1.0 if p[3] > 0 else 0.0
    elif special == "land":
        out[3] = -1.0 if p[3] < 0 else 1.0
    elif special == "descent_cm":
        out[0] = _c_int(float32(p[0] * 100.0), 16, False) / 100.0
    elif special == "digicam_control":
        x, y = _c_int(msg_fields["x"], 8, False), _c_int(msg_fields["y"], 8, False)
    elif special == "digicam_configure":
        x, y = _c_int(msg_fields["x"], 8, False), _c_int(msg_fields["y"], 8, False)
        z = float32(msg_fields["z"])
    if located:
        mx, my, mz, mframe = msg_fields["x"], msg_fields["y"], msg_fields["z"], msg_fields["frame"]
        if not -900000000 <= mx <= 900000000:
            return M.MAV_MISSION_INVALID_PARAM5_X, None
        if not -1800000000 <= my <= 1800000000:
            return M.MAV_MISSION_INVALID_PARAM6_Y, None
        if math.isnan(mz) or abs(mz) >= LOCATION_ALT_MAX_M:
            return M.MAV_MISSION_INVALID_PARAM7, None
        if mframe in _RELATIVE:
            frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT
        elif mframe in _TERRAIN:
            frame = M.MAV_FRAME_GLOBAL_TERRAIN_ALT
        elif mframe in _ABSOLUTE:
            frame = M.MAV_FRAME_GLOBAL
        else:
            return M.MAV_MISSION_UNSUPPORTED_FRAME, None
        x, y = mx, my
        alt_cm = _c_int(float32(float32(mz) * 100.0), 32, True)  # Location.alt is int32 cm
        z = float32(alt_cm / 100.0)
    return M.MAV_MISSION_ACCEPTED, Item(seq, frame, cmd, 0, 1, out[0], out[1], out[2], out[3], x, y, z, mission_type)


# -- mission_type FENCE and RALLY (AC_PolyFence_loader, AP_Rally), as measured on ArduCopter 4.1 SITL -----------
FENCE_COMMANDS = {
    M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION,
}
POLYGON_COMMANDS = {M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION}


def fence_command_problem(cmd: int, mission_type: int) -> int | None:
    if mission_type == M.MAV_MISSION_TYPE_FENCE and cmd not in FENCE_COMMANDS:
        return int(M.MAV_MISSION_UNSUPPORTED)
    if mission_type == M.MAV_MISSION_TYPE_RALLY and cmd != M.MAV_CMD_NAV_RALLY_POINT:
        return int(M.MAV_MISSION_UNSUPPORTED)
    return None


def store_fence_or_rally(fields: dict[str, Any], seq: int, mission_type: int) -> tuple[int, Item | None]:
    """A fence vertex or circle reads back in frame 0 with its vertex count or radius in whole metres; a rally
    point in frame 3 with its altitude in whole metres (an int16); the rest 0, autocontinue 0."""
    cmd = fields["command"]
    problem = fence_command_problem(cmd, mission_type)
    if problem is not None:
        return problem, None
    x, y = fields["x"], fields["y"]
    if not -900000000 <= x <= 900000000:
        return M.MAV_MISSION_INVALID_PARAM5_X, None
    if not -1800000000 <= y <= 1800000000:
        return M.MAV_MISSION_INVALID_PARAM6_Y, None
    if mission_type == M.MAV_MISSION_TYPE_FENCE:
        return M.MAV_MISSION_ACCEPTED, Item(seq, M.MAV_FRAME_GLOBAL, cmd, 0, 0, float(math.trunc(float32(
            fields["param1"]))), 0.0, 0.0, 0.0, x, y, 0.0, mission_type)
    return M.MAV_MISSION_ACCEPTED, Item(seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, cmd, 0, 0, 0.0, 0.0, 0.0, 0.0, x, y,
                                        float(_c_int(fields["z"], 16, True)), mission_type)


def polygon_runs(items: list[Item]) -> list[tuple[int, int]]:
    """(declared vertex count, vertices given) of each run of polygon vertices, in order."""
    runs: list[tuple[int, int]] = []
    i = 0
    while i < len(items):
        it = items[i]
        if it.command not in POLYGON_COMMANDS:
            i += 1
            continue
        declared = int(it.param1)
        given = 0
        while i < len(items) and items[i].command == it.command and given < max(declared, 1):
            given += 1
            i += 1
        runs.append((declared, given))
    return runs


def fence_problem(items: list[Item]) -> int | None:
    """ArduCopter refuses a fence whose polygon has fewer than 3 vertices or fewer than its param1 declares."""
    for declared, given in polygon_runs(items):
        if declared < 3 or given < declared:
            return int(M.MAV_MISSION_ERROR)
    return None
