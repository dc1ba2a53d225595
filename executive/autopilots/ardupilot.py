"""ArduCopter: the ArduPilot flavour the executive flies (measured on ArduCopter 4.1 SITL, ../shared/ardupilot-sitl).

What it keeps of each mission item: ArduPilot packs each item into its own compact ``Mission_Command``
(AP_Mission::mavlink_int_to_mission_cmd) and rebuilds a MISSION_ITEM_INT from it on download
(mission_cmd_to_mavlink_int): a waypoint's hold time comes back in whole seconds, its acceptance radius, pass
radius and yaw as 0, altitudes in centimetres, and a command without a position in frame 0. These rules were
measured on ArduCopter 4.1 SITL (``tests/sitl`` holds them to it) and agree with AP_Mission.cpp of that release.

Its fence (AC_Fence): FENCE_ENABLE, FENCE_TYPE (bits: 1 maximum altitude, 2 circle around home, 4 the polygons
and circles uploaded with mission_type FENCE), FENCE_ACTION, FENCE_ALT_MAX, FENCE_RADIUS.
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.flavour import FenceSwitch, Flavour, ReturnAltitude, VehicleClass
from executive.autopilots.modes import ModeRoles
from executive.autopilots.storage import CM, DROP, F32, FLAG, INT, POS, SIGN, Kept, Storage
from executive.mavlink import quirks
from executive.mavlink.mission_items import MissionItem

# ArduPilot: a located command keeps x/y in degE7 and z in cm; others read back 0/0/0 in frame 0.
_AP_LOC: dict[str, Any] = dict(location=True, xy=POS, z=CM)
C = mavlink
ARDUPILOT_KEPT: dict[int, Kept] = {
    C.MAV_CMD_NAV_WAYPOINT: Kept((INT, DROP, DROP, DROP), **_AP_LOC),   # hold s only (Copter)
    C.MAV_CMD_NAV_LOITER_UNLIM: Kept((DROP, DROP, INT, DROP), **_AP_LOC),  # radius with its sign
    C.MAV_CMD_NAV_LOITER_TURNS: Kept((INT, DROP, INT, FLAG), **_AP_LOC),
    C.MAV_CMD_NAV_LOITER_TIME: Kept((INT, DROP, SIGN, FLAG), **_AP_LOC),
    C.MAV_CMD_NAV_RETURN_TO_LAUNCH: Kept((DROP, DROP, DROP, DROP)),
    C.MAV_CMD_NAV_LAND: Kept((INT, DROP, DROP, SIGN), **_AP_LOC),
    C.MAV_CMD_NAV_TAKEOFF: Kept((INT, DROP, DROP, DROP), **_AP_LOC),   # yaw (param4) dropped
    C.MAV_CMD_NAV_CONTINUE_AND_CHANGE_ALT: Kept((INT, DROP, DROP, DROP), **_AP_LOC),
    C.MAV_CMD_NAV_LOITER_TO_ALT: Kept((DROP, INT, DROP, FLAG), **_AP_LOC),
    C.MAV_CMD_NAV_SPLINE_WAYPOINT: Kept((INT, DROP, DROP, DROP), **_AP_LOC),
    C.MAV_CMD_NAV_GUIDED_ENABLE: Kept((INT, DROP, DROP, DROP)),
    C.MAV_CMD_NAV_DELAY: Kept((F32, INT, INT, INT)),
    C.MAV_CMD_NAV_PAYLOAD_PLACE: Kept((CM, DROP, DROP, DROP), **_AP_LOC),
    C.MAV_CMD_CONDITION_DELAY: Kept((F32, DROP, DROP, DROP)),
    C.MAV_CMD_CONDITION_DISTANCE: Kept((F32, DROP, DROP, DROP)),
    C.MAV_CMD_CONDITION_YAW: Kept((F32, F32, INT, INT)),
    C.MAV_CMD_DO_SET_MODE: Kept((INT, DROP, DROP, DROP)),
    C.MAV_CMD_DO_JUMP: Kept((INT, INT, DROP, DROP)),                   # target seq, repeat count
    C.MAV_CMD_DO_CHANGE_SPEED: Kept((INT, F32, INT, DROP)),
    C.MAV_CMD_DO_SET_HOME: Kept((INT, DROP, DROP, DROP), **_AP_LOC),
    C.MAV_CMD_DO_SET_RELAY: Kept((INT, INT, DROP, DROP)),
    C.MAV_CMD_DO_REPEAT_RELAY: Kept((INT, INT, F32, DROP)),
    C.MAV_CMD_DO_SET_SERVO: Kept((INT, INT, DROP, DROP)),
    C.MAV_CMD_DO_REPEAT_SERVO: Kept((INT, INT, INT, F32)),
    C.MAV_CMD_DO_LAND_START: Kept((DROP, DROP, DROP, DROP), **_AP_LOC),
    C.MAV_CMD_DO_SET_ROI: Kept((INT, DROP, DROP, DROP), **_AP_LOC),
    C.MAV_CMD_DO_DIGICAM_CONFIGURE: Kept((INT, INT, F32, INT), xy=INT, z=F32),
    C.MAV_CMD_DO_DIGICAM_CONTROL: Kept((INT, INT, INT, INT), xy=INT),  # x: shoot, y: command id
    C.MAV_CMD_DO_MOUNT_CONTROL: Kept((F32, F32, F32, DROP)),
    C.MAV_CMD_DO_SET_CAM_TRIGG_DIST: Kept((F32, DROP, INT, DROP)),  # meters, and trigger (measured on 4.1 SITL)
    C.MAV_CMD_DO_FENCE_ENABLE: Kept((INT, DROP, DROP, DROP)),
    C.MAV_CMD_DO_PARACHUTE: Kept((INT, DROP, DROP, DROP)),
    C.MAV_CMD_DO_GRIPPER: Kept((INT, INT, DROP, DROP)),
    C.MAV_CMD_DO_AUTOTUNE_ENABLE: Kept((INT, DROP, DROP, DROP)),
    C.MAV_CMD_DO_GUIDED_LIMITS: Kept((INT, F32, F32, F32)),
    C.MAV_CMD_DO_WINCH: Kept((INT, INT, F32, F32)),
    # mission_type FENCE and RALLY, measured on ArduCopter 4.1 SITL: every vertex and circle reads back in frame 0
    # (GLOBAL) with its vertex count or radius in whole metres; a rally point in frame 3 with its altitude in whole
    # metres (AC_PolyFence_loader, AP_Rally's int16 alt), params 2..4 as 0.
    **{cmd: Kept((INT, DROP, DROP, DROP), location=True, xy=POS, z=DROP) for cmd in (
        C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, C.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
        C.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, C.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)},
    C.MAV_CMD_NAV_RALLY_POINT: Kept((DROP, DROP, DROP, DROP), location=True, xy=POS, z=INT),
}

# Frames as each autopilot reports them back (a located command; others below).
_AP_FRAME = {
    C.MAV_FRAME_GLOBAL: C.MAV_FRAME_GLOBAL, C.MAV_FRAME_GLOBAL_INT: C.MAV_FRAME_GLOBAL,
    C.MAV_FRAME_MISSION: C.MAV_FRAME_GLOBAL,
    C.MAV_FRAME_GLOBAL_RELATIVE_ALT: C.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    C.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: C.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    C.MAV_FRAME_GLOBAL_TERRAIN_ALT: C.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    C.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT: C.MAV_FRAME_GLOBAL_TERRAIN_ALT,
}

STORAGE = Storage("ArduPilot", ARDUPILOT_KEPT, home_slot=True, frames=_AP_FRAME, unlocated_frame=C.MAV_FRAME_GLOBAL)

FENCE_ALT_MAX, FENCE_CIRCLE, FENCE_POLYGON = 1, 2, 4  # FENCE_TYPE's bits
FENCE_ACTION = {"report": 0, "rtl": 1, "land": 2, "hold": 4}  # 4: brake


def mode_numbers(vehicle_type: int | None, name: str) -> tuple[float, ...] | None:
    """DO_SET_MODE's params on ArduPilot: one custom_mode, numbered per vehicle (pymavlink's tables, by MAV_TYPE;
    a quadrotor's without a HEARTBEAT)."""
    from executive.mavlink.mavutil_v2 import mavutil  # loaded by the link already; `check` never needs it
    mapping = mavutil.mode_mapping_byname(vehicle_type or mavlink.MAV_TYPE_QUADROTOR)
    if not mapping or name not in mapping:
        return None
    return (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mapping[name])


def fence_parameters(max_altitude_m: float, max_distance_m: float, shapes: bool,
                     action: str) -> list[tuple[str, float]]:
    """AC_Fence's parameters for a fence; FENCE_ENABLE last: enabled only once it says what to enforce."""
    kinds = ((FENCE_ALT_MAX if max_altitude_m else 0) | (FENCE_CIRCLE if max_distance_m else 0)
             | (FENCE_POLYGON if shapes else 0))
    out = [("FENCE_TYPE", float(kinds)), ("FENCE_ACTION", float(FENCE_ACTION[action]))]
    if max_altitude_m:
        out.append(("FENCE_ALT_MAX", max_altitude_m))
    if max_distance_m:
        out.append(("FENCE_RADIUS", max_distance_m))
    return [*out, ("FENCE_ENABLE", 1.0)]


class ArduPilotFlavour(Flavour):  # adds methods only: its fields, __init__ and frozenness are Flavour's
    """An ArduPilot vehicle: its modes numbered by pymavlink's tables for its MAV_TYPE, its fence AC_Fence's."""

    def mode_params(self, vehicle_type: int | None, name: str) -> tuple[float, ...] | None:
        return mode_numbers(vehicle_type, name)

    def fence_parameters(self, max_altitude_m: float, max_distance_m: float, shapes: bool,
                         action: str) -> list[tuple[str, float]]:
        return fence_parameters(max_altitude_m, max_distance_m, shapes, action)


ARDUCOPTER = ArduPilotFlavour(
    name="ardupilot", mav_autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, label="ArduCopter",
    vehicle_classes=frozenset({VehicleClass.MULTIROTOR, VehicleClass.HELICOPTER}),
    # ArduCopter arms in GUIDED (refused until the position estimate is good, unlike STABILIZE); BRAKE holds.
    roles=ModeRoles(arm="GUIDED", mission="AUTO", rtl="RTL", land="LAND", pause="BRAKE"),
    # Measured by MISSION_COUNT: ArduCopter 4.1 SITL stores 650 items, home (seq 0) included, and refuses 651.
    mission_capacity=650, measured_on="ArduCopter 4.1 SITL",
    storage=STORAGE,
    fence_switch=FenceSwitch("FENCE_ENABLE", (0.0,)),
    # RTL_ALT (cm, an INT16): an RTL below it climbs to it first, above it returns at its altitude (ModeRTL).
    return_altitude=ReturnAltitude("RTL_ALT", 100.0, whole=True),
    # ArduPilot refuses MAV_CMD_IMAGE_START_CAPTURE in a mission (MAV_MISSION_UNSUPPORTED on 4.1); its mission
    # camera trigger is MAV_CMD_DO_DIGICAM_CONTROL with x (shooting command) 1.
    photo=MissionItem(mavlink.MAV_CMD_DO_DIGICAM_CONTROL, frame=mavlink.MAV_FRAME_MISSION, x=1),
    ekf_status_always=True,
    not_kept={
        (mavlink.MAV_CMD_NAV_WAYPOINT, "param2"):
            "acceptance_radius_m {value:g} m is not kept by ArduPilot per waypoint: its WPNAV_RADIUS "
            "parameter (cm) decides when a waypoint is reached",
        (mavlink.MAV_CMD_NAV_WAYPOINT, "param1"):
            "hold_s {value:g} s is kept in whole seconds by ArduPilot: it will hold {kept:g} s",
    },
    link=quirks.ARDUPILOT,  # its legacy stream groups answer REQUEST_DATA_STREAM
)
