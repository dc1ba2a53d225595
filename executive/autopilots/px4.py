"""PX4: the flavour measured on PX4 1.17 SITL (../shared/px4-sitl), multicopter and SIH.

What it keeps of each mission item: float32 params and altitudes, but frame 3 reported as 6
(GLOBAL_RELATIVE_ALT_INT). Its fence (Geofence): GF_ACTION, GF_MAX_HOR_DIST and GF_MAX_VER_DIST (0: off); its
uploaded polygons and circles are checked whenever GF_ACTION is not 0, so it has no enable of its own.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.flavour import FenceSwitch, Flavour, ReturnAltitude
from executive.autopilots.modes import ModeRoles
from executive.autopilots.storage import DROP, F32, F32_INT, POS, Kept, Storage
from executive.mavlink import quirks

C = mavlink
_PX4_NAV: dict[str, Any] = dict(location=True, xy=POS, z=F32)
PX4_KEPT: dict[int, Kept] = {
    cmd: Kept(**_PX4_NAV) for cmd in (
        C.MAV_CMD_NAV_WAYPOINT, C.MAV_CMD_NAV_LOITER_UNLIM, C.MAV_CMD_NAV_LOITER_TURNS,
        C.MAV_CMD_NAV_LOITER_TIME, C.MAV_CMD_NAV_LAND,
        C.MAV_CMD_NAV_LOITER_TO_ALT, C.MAV_CMD_DO_SET_ROI_LOCATION, C.MAV_CMD_NAV_VTOL_TAKEOFF,
        C.MAV_CMD_NAV_VTOL_LAND,
        # mission_type FENCE and RALLY (measured on PX4 1.17 SITL): float32 radius and vertex count, float32
        # rally altitude, frame 3 read back as 6 like a waypoint's. A rally point keeps the frame it was sent
        # in, but MISSION_ITEM_INT reads back 6 for 3 and 6 alike (5 for 0 and 5): see Storage.frame_unseen.
        C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        C.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, C.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, C.MAV_CMD_NAV_RALLY_POINT)
}
# Measured on PX4 SITL (tests/sitl/test_real_world_files.py): a take-off's param1 (minimum pitch) reads back 0.
PX4_KEPT[C.MAV_CMD_NAV_TAKEOFF] = Kept((DROP, F32, F32, F32), **_PX4_NAV)
# Any other command: float32 params, and param5/6 (MISSION_ITEM_INT x/y) through a float32 as well
# (DO_GRIPPER's x -300701000 read back -300700992).
_PX4_OTHER = Kept((F32, F32, F32, F32), xy=F32_INT, z=F32)

_PX4_FRAME = {
    C.MAV_FRAME_GLOBAL: C.MAV_FRAME_GLOBAL_INT,
    C.MAV_FRAME_GLOBAL_RELATIVE_ALT: C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    C.MAV_FRAME_GLOBAL_TERRAIN_ALT: C.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
}

# PX4 1.17 SITL keeps a rally point's frame as sent and its RTL takes only 0 and 3 ("RTL: unsupported MAV_FRAME"
# for 5 and 6, then it flew off), yet MISSION_ITEM_INT reads 3 and 6 back alike as 6 (measured in
# tests/sitl/test_rally.py).
STORAGE = Storage("PX4", PX4_KEPT, home_slot=False, frames=_PX4_FRAME, other=_PX4_OTHER,
                  hidden_frames=frozenset({C.MAV_MISSION_TYPE_RALLY}))

# PX4 sends its second COMMAND_ACK for DO_SET_MODE ~10 ms after the first (at 1x, on SITL);
# a radio link adds its latency to both, so this is generous.
SECOND_ACK_S = 0.3
GF_ACTION = {"report": 1, "hold": 2, "rtl": 3, "land": 5}


class Px4Flavour(Flavour):  # adds methods only: its fields, __init__ and frozenness are Flavour's
    """PX4: main and sub mode for DO_SET_MODE (pymavlink's px4_map), its fence Geofence's."""

    def mode_params(self, vehicle_type: int | None, name: str) -> tuple[float, ...] | None:
        from executive.mavlink.mavutil_v2 import mavutil  # loaded by the link already; `check` never needs it
        if name not in mavutil.px4_map:
            return None
        base, main, sub = mavutil.px4_map[name]
        return (base, main, sub)

    def fence_parameters(self, max_altitude_m: float, max_distance_m: float, shapes: bool,
                         action: str) -> list[tuple[str, float]]:
        return [("GF_MAX_HOR_DIST", max_distance_m), ("GF_MAX_VER_DIST", max_altitude_m),
                ("GF_ACTION", float(GF_ACTION[action]))]


PX4 = Px4Flavour(
    name="px4", mav_autopilot=mavlink.MAV_AUTOPILOT_PX4, label="PX4",
    # PX4 leaves AUTO.MISSION at the end: its RTL item switches to AUTO.RTL, and after a last item that does not
    # return it holds in AUTO.LOITER (../shared/px4-sitl/README.md, measured). It acks DO_SET_MODE twice:
    # ACCEPTED at once, then the real result.
    roles=ModeRoles(arm="LOITER", mission="MISSION", rtl="RTL", land="LAND", pause="LOITER",
                    mission_end=("RTL", "LOITER", "LAND"), second_ack_s=SECOND_ACK_S),
    # Measured by MISSION_COUNT: PX4 1.17 SITL stores 10000 items and refuses 10001.
    mission_capacity=10000, measured_on="PX4 1.17 SITL",
    storage=STORAGE,
    fence_switch=FenceSwitch("GF_ACTION", (0.0,)),
    # RTL_RETURN_ALT (m): Return mode's minimum altitude above home for the way home (near home its cone,
    # RTL_CONE_ANG, may return lower).
    return_altitude=ReturnAltitude("RTL_RETURN_ALT", 1.0),
    waypoint_yaw=math.nan,  # NaN keeps the yaw mode
    # PX4 sends integer parameters bytewise (MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE); ArduPilot casts.
    params_bytewise=True,
    link=quirks.PX4,  # it sends each reached seq about 10 times, ~1 s apart (../shared/px4-sitl/README.md)
)
