"""Each autopilot's modes: the names the executive uses them by, and the numbers DO_SET_MODE carries."""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.identity import Autopilot

# PX4 sends its second COMMAND_ACK for DO_SET_MODE ~10 ms after the first (at 1x, on SITL);
# a radio link adds its latency to both, so this is generous.
PX4_SECOND_ACK_S = 0.3


@dataclass(frozen=True)
class ModeRoles:
    """The autopilot's names for the modes the executive uses."""

    arm: str  # the mode to arm in, under executive control, with position hold
    mission: str
    rtl: str
    land: str
    pause: str  # hold where it is, whatever the sticks say (a mission paused from the onboard API)
    # Modes the autopilot switches to by itself as the mission's final item runs (not an override).
    mission_end: tuple[str, ...] = ()
    # DO_SET_MODE's COMMAND_ACK is provisional for this long: a second ack in that time is the answer.
    second_ack_s: float = 0.0


MODE_ROLES = {
    # ArduCopter arms in GUIDED (refused until the position estimate is good, unlike STABILIZE).
    Autopilot.ARDUPILOT: ModeRoles(arm="GUIDED", mission="AUTO", rtl="RTL", land="LAND", pause="BRAKE"),
    # PX4 leaves AUTO.MISSION at the end: its RTL item switches to AUTO.RTL, and after a last
    # item that does not return it holds in AUTO.LOITER (../shared/px4-sitl/README.md, measured).
    # It acks DO_SET_MODE twice: ACCEPTED at once, then the real result.
    Autopilot.PX4: ModeRoles(arm="LOITER", mission="MISSION", rtl="RTL", land="LAND", pause="LOITER",
                             mission_end=("RTL", "LOITER", "LAND"), second_ack_s=PX4_SECOND_ACK_S),
}


def roles_for(autopilot: Autopilot | None) -> ModeRoles:
    """The mode roles of ``autopilot``; ArduPilot's for one the executive has no table for."""
    return MODE_ROLES.get(autopilot or Autopilot.ARDUPILOT, MODE_ROLES[Autopilot.ARDUPILOT])


def mode_params(autopilot: Autopilot | None, vehicle_type: int | None, name: str) -> tuple[float, ...] | None:
    """DO_SET_MODE's params for mode ``name``: PX4 takes main and sub mode, ArduPilot one custom_mode.
    None: this autopilot has no such mode."""
    from executive.mavlink.mavutil_v2 import mavutil  # loaded by the link already; `check` never needs it
    if autopilot is Autopilot.PX4:
        if name not in mavutil.px4_map:
            return None
        base, main, sub = mavutil.px4_map[name]
        return (base, main, sub)
    mapping = mavutil.mode_mapping_byname(vehicle_type or mavlink.MAV_TYPE_QUADROTOR)
    if not mapping or name not in mapping:
        return None
    return (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mapping[name])
