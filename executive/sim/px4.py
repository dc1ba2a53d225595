"""What PX4 (1.17, SITL with SIH) does differently from ArduCopter: the facts that personality.Px4 speaks.

Its own description, from ``../shared/px4-sitl/README.md`` (measured on PX4
SITL) and held to PX4 SITL by ``tests/sitl/test_differential.py``; it shares
no code with the executive.

- HEARTBEAT: autopilot MAV_AUTOPILOT_PX4, base_mode 29 (157 armed),
  custom_mode = main_mode << 16 | sub_mode << 24; AUTO.LOITER from boot.
- DO_SET_MODE (params 1, 2, 3 = base, main, sub) is answered twice: ACCEPTED
  at once, then the real result; a mode it cannot enter without an RC
  (POSCTL, ALTCTL, MANUAL...) is TEMPORARILY_REJECTED with a STATUSTEXT.
- Arming is refused (TEMPORARILY_REJECTED) for the first ~4 s, with
  "Arming denied: Resolve system health failures first" in two chunks.
- Missions: no home slot (seq 0 is the first item sent), every item asked
  for with MISSION_REQUEST_INT, kept as float32; frame 3 reads back as 6.
- Rally points keep the frame sent (0, 3, 5 or 6) and read back by altitude
  kind only (3 and 6 as 6 by MISSION_REQUEST_INT, as 3 by MISSION_REQUEST);
  its RTL flies to the closest of home and those in frame 0 or 3.
- The RTL item ends the mission in AUTO.RTL; after a last item that does not
  return or land, AUTO.LOITER; DO items never show as current; an item
  reached is reported with the seq of the last non-position item after it
  (its DO items, or an RTL), about 10 times, 1 s apart.
- Its simulated battery drains while armed to SIM_BAT_MIN_PCT over
  SIM_BAT_DRAIN seconds (full again when disarmed); no battery failsafe.
"""

from __future__ import annotations

import math
import struct
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import storage
from executive.sim.items import Item

M = mavlink2

# PX4 main modes (px4_custom_mode.h) and AUTO's sub modes.
MAIN_MANUAL, MAIN_ALTCTL, MAIN_POSCTL, MAIN_AUTO, MAIN_ACRO, MAIN_OFFBOARD, MAIN_STABILIZED = 1, 2, 3, 4, 5, 6, 7
AUTO_TAKEOFF, AUTO_LOITER, AUTO_MISSION, AUTO_RTL, AUTO_LAND = 2, 3, 4, 5, 6

# PX4's name -> (main, sub) and the simulator's own flight mode it flies as.
MODES: dict[str, tuple[int, int]] = {
    "MANUAL": (MAIN_MANUAL, 0), "ALTCTL": (MAIN_ALTCTL, 0), "POSCTL": (MAIN_POSCTL, 0),
    "ACRO": (MAIN_ACRO, 0), "OFFBOARD": (MAIN_OFFBOARD, 0), "STABILIZED": (MAIN_STABILIZED, 0),
    "TAKEOFF": (MAIN_AUTO, AUTO_TAKEOFF), "LOITER": (MAIN_AUTO, AUTO_LOITER), "MISSION": (MAIN_AUTO, AUTO_MISSION),
    "RTL": (MAIN_AUTO, AUTO_RTL), "LAND": (MAIN_AUTO, AUTO_LAND),
}
FLOWN_AS = {"LOITER": "LOITER", "MISSION": "AUTO", "RTL": "RTL", "LAND": "LAND", "TAKEOFF": "TAKEOFF",
            "POSCTL": "POSHOLD"}  # POSCTL only for an RC pilot (the mode:POSCTL@T fault): it holds
PX4_NAME = {v: k for k, v in FLOWN_AS.items()}
# Without an RC these need a stick input PX4 does not have (its text, as PX4 SITL sends it).
NOT_AVAILABLE = {"MANUAL": "Manual", "ALTCTL": "Altitude", "POSCTL": "Position", "ACRO": "Acro",
                 "STABILIZED": "Stabilized", "OFFBOARD": "Offboard"}
ARMABLE = {"LOITER", "AUTO", "TAKEOFF"}

BASE_MODE_DISARMED = 29  # CUSTOM_MODE | AUTO | GUIDED | STABILIZE, as PX4 SITL sends it
BASE_MODE_ARMED = 157

ARMING_TEXT_FROM = 0.7  # of the refusal window (SITL: ~4 s, the text from ~2.8 s): before, refusals say nothing
ARMING_DENIED_TEXT = "Arming denied: Resolve system health failures first"
MIS_TAKEOFF_ALT_M = 2.5
REACHED_REPEATS = 10
REACHED_PERIOD_S = 1.0

MISSION_STATE_NO_MISSION, MISSION_STATE_NOT_STARTED, MISSION_STATE_ACTIVE = 1, 2, 3
MISSION_STATE_COMPLETE = 5

PARAMS: dict[str, float] = {
    "SIM_BAT_DRAIN": 60.0,   # s from full to the floor while armed
    "SIM_BAT_MIN_PCT": 50.0,  # the floor
    "MIS_TAKEOFF_ALT": MIS_TAKEOFF_ALT_M,
    # Geofence (GF_ACTION 0 none, 1 warning, 2 hold, 3 return, 4 terminate, 5 land; distances 0: off) and RTL.
    "GF_ACTION": 2.0,
    "GF_MAX_HOR_DIST": 0.0,
    "GF_MAX_VER_DIST": 0.0,
    "RTL_TYPE": 0.0,
    # The altitude above home its RTL climbs to first. PX4's own default is 60 m, and its cone (RTL_CONE_ANG 45)
    # brings that down near home (SITL returned at 30 m above home from a survey at 20 m); the simulator's PX4
    # climbs to RTL_RETURN_ALT wherever it is, and starts at 15 m, as its ArduCopter's RTL_ALT.
    "RTL_RETURN_ALT": 15.0,
}
# MAV_PARAM_TYPE of each integer parameter (as PX4 1.17 SITL reports them; sent bytewise, not cast).
PARAM_TYPES: dict[str, int] = {"GF_ACTION": 6, "RTL_TYPE": 6}

FLIGHT_SW_VERSION = 0x01110040  # 1.17.0 alpha, as PX4 SITL reports

# What PX4 streams without being asked (Hz, of simulated time).
STREAMS_HZ = {
    M.MAVLINK_MSG_ID_SYS_STATUS: 2.0, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0, M.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.5, M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0, M.MAVLINK_MSG_ID_ATTITUDE: 10.0,
}


def custom_mode(name: str) -> int:
    main, sub = MODES[name]
    return main << 16 | sub << 24


def mode_from_params(main: float, sub: float) -> str | None:
    for name, (m, s) in MODES.items():
        if int(main) == m and (int(sub) == s or m != MAIN_AUTO):
            return name
    return None


def float32(v: float) -> float:
    return float(struct.unpack("<f", struct.pack("<f", v))[0])


# Commands PX4's mission accepts (the ones tried on SITL, and the usual NAV/DO set). PX4 1.17 SITL
# refuses NAV_LOITER_TURNS and CONDITION_YAW with MAV_MISSION_UNSUPPORTED (measured).
MISSION_COMMANDS = {
    M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LOITER_TO_ALT,
    M.MAV_CMD_NAV_DELAY, M.MAV_CMD_DO_JUMP, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_DO_SET_HOME,
    M.MAV_CMD_DO_SET_SERVO, M.MAV_CMD_DO_LAND_START, M.MAV_CMD_DO_SET_ROI_LOCATION, M.MAV_CMD_DO_SET_ROI_NONE,
    M.MAV_CMD_DO_DIGICAM_CONTROL, M.MAV_CMD_DO_DIGICAM_CONFIGURE, M.MAV_CMD_DO_MOUNT_CONTROL,
    M.MAV_CMD_DO_SET_CAM_TRIGG_DIST, M.MAV_CMD_IMAGE_START_CAPTURE, M.MAV_CMD_IMAGE_STOP_CAPTURE,
    M.MAV_CMD_VIDEO_START_CAPTURE, M.MAV_CMD_VIDEO_STOP_CAPTURE, M.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW,
    M.MAV_CMD_CONDITION_DELAY, M.MAV_CMD_CONDITION_DISTANCE, M.MAV_CMD_DO_VTOL_TRANSITION,
    M.MAV_CMD_NAV_VTOL_TAKEOFF, M.MAV_CMD_NAV_VTOL_LAND, M.MAV_CMD_DO_GRIPPER,
}
# Commands whose x/y/z PX4 keeps as a position.
_POSITIONED = {
    M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LAND,
    M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LOITER_TO_ALT, M.MAV_CMD_DO_SET_ROI_LOCATION,
    M.MAV_CMD_NAV_VTOL_TAKEOFF, M.MAV_CMD_NAV_VTOL_LAND,
}
# Frames of a located item as PX4 stores them (it keeps the _INT form).
_FRAMES = {
    M.MAV_FRAME_GLOBAL: M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_INT: M.MAV_FRAME_GLOBAL_INT,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT: M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT: M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    M.MAV_FRAME_MISSION: M.MAV_FRAME_MISSION,
}


def store(fields: dict[str, Any], seq: int, mission_type: int) -> tuple[int, Any]:
    """(MAV_MISSION_RESULT, the item as PX4 reads it back) for one received item."""
    cmd = fields["command"]
    if mission_type == 0 and cmd not in MISSION_COMMANDS:
        return M.MAV_MISSION_UNSUPPORTED, None
    frame = _FRAMES.get(fields["frame"])
    if frame is None:
        return M.MAV_MISSION_UNSUPPORTED_FRAME, None
    located = cmd in _POSITIONED
    if located and frame == M.MAV_FRAME_MISSION:
        return M.MAV_MISSION_UNSUPPORTED, None  # measured: a NAV_TAKEOFF in frame 2 is refused so
    params = [float32(fields[f"param{i}"]) for i in range(1, 5)]
    if cmd == M.MAV_CMD_NAV_TAKEOFF:
        params[0] = 0.0  # measured: its minimum pitch reads back 0
    z = float32(fields["z"])
    if math.isnan(z):
        return M.MAV_MISSION_INVALID_PARAM7, None
    x, y = int(fields["x"]), int(fields["y"])
    if not located:  # kept as float params: measured, DO_GRIPPER's x -300701000 reads back -300700992
        x, y = int(float32(float(x))), int(float32(float(y)))
    return M.MAV_MISSION_ACCEPTED, Item(seq, frame, cmd, 0, 1, params[0], params[1], params[2], params[3],
                                        x, y, z, mission_type)


def chunks(text: str) -> list[str]:
    """A STATUSTEXT longer than 50 characters, split as PX4 splits it."""
    parts = [text[i:i + 50] for i in range(0, len(text), 50)] or [""]
    if len(parts[-1]) == 50:
        parts.append("")  # the last chunk must be short, or the receiver waits for more
    return parts


# mission_type FENCE and RALLY, as measured on PX4 1.17 SITL: float32 params and altitude, positions exact, frame
# 3 read back as 6; a polygon of fewer than 3 vertices is refused (MAV_MISSION_ERROR), one shorter than its
# param1 declares is accepted.
# A rally point keeps the frame it was sent in (0, 3, 5 or 6), which its RTL reads: see read_frame, rtl_places.
def store_fence_or_rally(fields: dict[str, Any], seq: int, mission_type: int) -> tuple[int, Any]:
    problem = storage.fence_command_problem(fields["command"], mission_type)
    if problem is not None:
        return problem, None
    frame = _FRAMES.get(fields["frame"])
    if frame is None or frame == M.MAV_FRAME_MISSION:
        return M.MAV_MISSION_UNSUPPORTED_FRAME, None
    if mission_type == M.MAV_MISSION_TYPE_RALLY:
        frame = fields["frame"]
    p1, p2, p3, p4 = (float32(fields[f"param{i}"]) for i in range(1, 5))
    return M.MAV_MISSION_ACCEPTED, Item(seq, frame, fields["command"], 0,
                                        1 if mission_type == M.MAV_MISSION_TYPE_RALLY else 0, p1, p2, p3, p4,
                                        int(fields["x"]), int(fields["y"]), float32(fields["z"]), mission_type)


def fence_problem(items: list[Any]) -> int | None:
    for declared, given in storage.polygon_runs(items):
        if declared < 3 or given < 3:
            return int(M.MAV_MISSION_ERROR)
    return None


# Read back, a located item's frame says only whether its altitude is above home or AMSL, in the form asked for:
# a rally point kept in 3 or 6 comes back 6 by MISSION_REQUEST_INT and 3 by MISSION_REQUEST (0 or 5: 5 and 0).
_READ_BACK = {M.MAV_FRAME_GLOBAL: (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT),
              M.MAV_FRAME_GLOBAL_INT: (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT),
              M.MAV_FRAME_GLOBAL_RELATIVE_ALT: (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT),
              M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: (M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                                    M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)}


def read_frame(frame: int, as_int: bool) -> int:
    pair = _READ_BACK.get(frame)
    return frame if pair is None else pair[as_int]


# PX4 1.17's RTL (RTL_TYPE 0, its default): the closest of home and the rally points more than 10 m from home
# (MAX_DIST_FROM_HOME_FOR_LAND_APPROACHES), a rally point taken only when 2 m (MIN_DIST_THRESHOLD) closer than
# home; it reads a rally point's position only in frame 0 or 3 (setSafepointAsDestination).
RTL_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT)
RALLY_MIN_FROM_HOME_M = 10.0
RALLY_CLOSER_BY_M = 2.0
UNSUPPORTED_FRAME_TEXT = "RTL: unsupported MAV_FRAME"


def rtl_places(rally: list[Any]) -> tuple[list[tuple[float, float]], int]:
    """(the rally points PX4's RTL can fly to, how many it cannot read: each says UNSUPPORTED_FRAME_TEXT)."""
    places = [(it.x / 1e7, it.y / 1e7) for it in rally if it.frame in RTL_FRAMES]
    return places, len(rally) - len(places)


def rtl_destination(here: tuple[float, float], home: tuple[float, float],
                    rally: list[tuple[float, float]]) -> tuple[float, float]:
    def metres(a: tuple[float, float], b: tuple[float, float]) -> float:
        return math.hypot(math.radians(b[0] - a[0]), math.radians(b[1] - a[1]) * math.cos(math.radians(a[0]))) \
            * 6371000.0
    best, best_m = home, metres(here, home)
    for point in rally:
        if metres(home, point) > RALLY_MIN_FROM_HOME_M and metres(here, point) + RALLY_CLOSER_BY_M < best_m:
            best, best_m = point, metres(here, point)
    return best
