"""What a flight's tlog says the vehicle did and what the executive asked of it: each message of the executive's
read for what it commands, the vehicle's modes, arming, landing and battery as its HEARTBEATs and SYS_STATUS
show them, and when the link was up. The campaign's rules (executive.campaign.invariants) are judged on these."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from executive.campaign.logs import Packet, Tlog
from executive.mavlink.mavutil_v2 import mavutil

mavlink = mavutil.mavlink
MODE_SETTLE_S = 5.0  # a commanded mode may take this long to show in the HEARTBEAT
# The executive may ask for the very mode the autopilot switched to on its own (both acting on one battery reading)
# before it has heard the switch: a request for that mode this soon after it is the two crossing, not a takeover.
# One tick (10 Hz) and the link between.
CROSSED_S = 0.15
PASSIVE = {"HEARTBEAT", "REQUEST_DATA_STREAM", "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST",
           "MISSION_ACK", "PARAM_REQUEST_READ", "PARAM_REQUEST_LIST", "SYSTEM_TIME", "TIMESYNC", "SETUP_SIGNING"}
PASSIVE_COMMANDS = {mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAV_CMD_REQUEST_MESSAGE}
# Modes PX4 enters by itself as its mission ends (its RTL item, a last item that does not return, its landing).
PX4_MISSION_END = {"RTL", "LOITER", "LAND", "AUTO.RTL", "AUTO.LOITER", "AUTO.LAND"}
# ... but from its RTL it lands (RTL_LAND_DELAY 0, its default): a hold there, its mission not done, is a pilot's
# (fleet campaign seed 7, mission 90: PX4 in its emergency RTL switched to LOITER 328 m from home, 40 m up; the
# executive took it for the pilot, the rules did not, and called the critical reading after it unanswered).
PX4_RETURNS = {"RTL", "AUTO.RTL"}
PX4_HOLDS = {"LOITER", "AUTO.LOITER"}


def command_of(p: Packet) -> int | None:
    return int(p.msg.command) if p.msg.get_type() in ("COMMAND_LONG", "COMMAND_INT") else None


def commands_something(p: Packet) -> bool:
    """A message of the executive's that acts on the vehicle (anything but reads and telemetry requests)."""
    kind = p.msg.get_type()
    if kind in PASSIVE:
        return False
    return not (kind in ("COMMAND_LONG", "COMMAND_INT") and command_of(p) in PASSIVE_COMMANDS)


def describe(p: Packet) -> str:
    command = command_of(p)
    if command is not None:
        name = mavlink.enums["MAV_CMD"][command].name if command in mavlink.enums["MAV_CMD"] else str(command)
        return f"COMMAND_LONG {name.removeprefix('MAV_CMD_')} ({p.msg.param1:g}, {p.msg.param2:g})"
    return str(p.msg.get_type())


def mode_asked(p: Packet, px4: bool) -> str | None:
    """The mode a message of the executive's asks for, or None."""
    command = command_of(p)
    if command == mavlink.MAV_CMD_DO_SET_MODE:
        if px4:
            return str(mavutil.interpret_px4_mode(mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                                  int(p.msg.param2) << 16 | int(p.msg.param3) << 24))
        name = mavutil.mode_mapping_acm.get(int(p.msg.param2))
        return None if name is None else str(name)
    if command == mavlink.MAV_CMD_NAV_LAND:
        return "LAND"
    if command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return "RTL"
    if command == mavlink.MAV_CMD_MISSION_START:
        return "MISSION" if px4 else "AUTO"
    return None


def is_land(mode: str | None) -> bool:
    return mode in ("LAND", "AUTO.LAND")


OFF_GROUND = (mavlink.MAV_LANDED_STATE_IN_AIR, mavlink.MAV_LANDED_STATE_TAKEOFF, mavlink.MAV_LANDED_STATE_LANDING)


@dataclass
class Track:
    """The vehicle as the tlog shows it: modes, arming, battery, takeovers."""

    px4: bool = False
    takeover: tuple[float, str] | None = None  # (t, the mode) of the first change nobody asked for
    takeover_index: int = -1
    armed_spans: int = 0
    # Disarms before the first MISSION_START accepted, with the vehicle said on the ground (EXTENDED_SYS_STATE) and
    # never in the air while armed: nothing flown (ArduCopter's DISARM_DELAY); StartMission arms it again, at most
    # twice.
    ground_disarms: int = 0
    landed_after_flight: float | None = None  # t of the first disarm after being armed and started
    landed_index: int = -1  # that HEARTBEAT's place among the tlog's packets (things sent later come after it)
    last_armed: bool = False
    last_alt_m: float | None = None
    last_landed_state: int | None = None


def track_of(tlog: Tlog) -> Track:
    track = Track()
    heartbeats = [p for p in tlog.packets if not p.out and p.msg.get_type() == "HEARTBEAT"
                  and p.msg.get_srcComponent() == 1]
    if heartbeats:
        track.px4 = heartbeats[0].msg.autopilot == mavlink.MAV_AUTOPILOT_PX4
    asked: list[tuple[float, str]] = []
    mode, armed = None, False
    mission_done = False
    started = False  # a MISSION_START accepted
    span_ground, span_flew = False, False  # while armed: said on the ground, said off it
    unasked: tuple[float, str, int] | None = None  # a switch nobody had asked for yet: a takeover, unless crossed
    for index, p in enumerate(tlog.packets):
        kind = p.msg.get_type()
        if unasked is not None and p.t - unasked[0] > CROSSED_S:
            track.takeover, track.takeover_index, unasked = (unasked[0], unasked[1]), unasked[2], None
        if p.out:
            wanted = mode_asked(p, track.px4)
            if wanted is not None:
                asked.append((p.t, wanted))
                if unasked is not None and wanted == unasked[1]:
                    unasked = None  # the same mode asked for before the switch could be heard: they crossed
            continue
        if kind == "EXTENDED_SYS_STATE":
            track.last_landed_state = p.msg.landed_state
            if armed:
                span_ground = span_ground or p.msg.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
                span_flew = span_flew or p.msg.landed_state in OFF_GROUND
        elif kind == "COMMAND_ACK" and p.msg.command == mavlink.MAV_CMD_MISSION_START \
                and p.msg.result == mavlink.MAV_RESULT_ACCEPTED:
            started = True
        elif kind == "MISSION_CURRENT" and getattr(p.msg, "mission_state", 0) == 5:  # MISSION_STATE_COMPLETE
            mission_done = True
        elif kind == "HEARTBEAT" and p.msg.get_srcComponent() == 1:
            now_armed = bool(p.msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            if now_armed and not armed:
                track.armed_spans += 1
                span_ground, span_flew = False, False
            if armed and not now_armed and not started and span_ground and not span_flew:
                track.ground_disarms += 1
            elif armed and not now_armed and track.landed_after_flight is None:
                track.landed_after_flight, track.landed_index = p.t, index
            new_mode = mavutil.mode_string_v10(p.msg)
            if mode is not None and new_mode != mode and armed and now_armed and track.takeover is None \
                    and unasked is None:
                recent = {m for t, m in asked if p.t - t <= MODE_SETTLE_S}
                own_end = track.px4 and (mission_done or (new_mode in PX4_MISSION_END
                                                          and not (mode in PX4_RETURNS and new_mode in PX4_HOLDS)))
                if new_mode not in recent and not own_end:
                    unasked = (p.t, new_mode, index)
            mode, armed = new_mode, now_armed
    if unasked is not None:
        track.takeover, track.takeover_index = (unasked[0], unasked[1]), unasked[2]
    track.last_armed = armed
    if tlog.last_position is not None:
        track.last_alt_m = tlog.last_position.relative_alt / 1000.0
    return track


def battery_readings(tlog: Tlog) -> list[tuple[float, float]]:
    """(remaining %, t) of each battery reading from the autopilot."""
    return [(float(p.msg.battery_remaining), p.t) for p in tlog.packets
            if not p.out and p.msg.get_type() in ("SYS_STATUS", "BATTERY_STATUS") and p.msg.battery_remaining >= 0]


def number(value: Any, default: float) -> float:
    return float(value) if isinstance(value, (int, float)) else default


def link_up_at(tlog: Tlog, t: float, parameters: dict[str, Any]) -> float:
    """When the executive could act on what came at ``t``: then, or, if the link was lost (no autopilot HEARTBEAT
    for ``link_timeout_s``: its failsafe in charge), at the HEARTBEAT that brought the link back."""
    timeout = number(parameters.get("link_timeout_s"), 3.0)
    beats = [p.t for p in tlog.packets if not p.out and p.msg.get_type() == "HEARTBEAT"
             and p.msg.get_srcComponent() == mavlink.MAV_COMP_ID_AUTOPILOT1]
    if any(t - timeout <= b <= t for b in beats):
        return t
    return next((b for b in beats if b > t), t)


def on_ground_at(tlog: Tlog, t: float) -> bool:
    """Whether the autopilot's last EXTENDED_SYS_STATE before ``t`` said the vehicle was on the ground (down after
    an RTL, not yet disarmed: no LAND is called for)."""
    state = None
    for p in tlog.packets:
        if p.t > t:
            break
        if not p.out and p.msg.get_type() == "EXTENDED_SYS_STATE":
            state = p.msg.landed_state
    return bool(state == mavlink.MAV_LANDED_STATE_ON_GROUND)
