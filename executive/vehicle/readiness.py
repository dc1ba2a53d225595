"""When the vehicle is ready: to arm (WaitStandby), and to have a mission planned from where it is (PlanRoute,
``bt-exec upload``). One home for the rules, so that a ground-station upload is held to what a flight is."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.registry import flavour_of
from executive.mavlink.names import state_name

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot


def not_ready_reason(t: Snapshot, min_fix_type: int, require_ekf: bool) -> str | None:
    """What still keeps the vehicle from being ready, or None."""
    if not t.link_ok:
        return "no autopilot heartbeat"
    if t.system_status != mavlink.MAV_STATE_STANDBY:
        return f"autopilot state {state_name(t.system_status)}, not STANDBY"
    if t.gps_fix_type is None or t.gps_fix_type < min_fix_type:
        return f"GPS fix type {t.gps_fix_type}, need {min_fix_type}"
    if not t.has_position:
        return "no position estimate (GLOBAL_POSITION_INT)"
    if require_ekf and t.ekf_ok is False:
        return "EKF not healthy"
    if require_ekf and t.ekf_ok is None and flavour_of(t.mav_autopilot, t.vehicle_type).ekf_status_always:
        return "no EKF_STATUS_REPORT yet"  # ArduPilot always streams it; ready without it is a guess
    return None


def take_off_point(t: Snapshot) -> tuple[float, float] | None:
    """Where a mission is planned from: home (HOME_POSITION), else the position, else None."""
    return t.home or position(t)


def position(t: Snapshot) -> tuple[float, float] | None:
    """The vehicle's position, or None: ArduCopter streams GLOBAL_POSITION_INT at 0/0 before its EKF has an
    origin, and that is no position."""
    if t.lat_deg is None or t.lon_deg is None or (t.lat_deg, t.lon_deg) == (0.0, 0.0):
        return None
    return (t.lat_deg, t.lon_deg)


def not_plannable_reason(t: Snapshot) -> str | None:
    """What a mission planned from here still lacks (a home and a position), or None."""
    if not t.link_ok:
        return "no autopilot heartbeat"
    if t.system_status not in (mavlink.MAV_STATE_STANDBY, mavlink.MAV_STATE_ACTIVE):
        # A booting ArduCopter ignores MISSION_COUNT while it calibrates its barometer (BOOT / CALIBRATING).
        return f"autopilot state {state_name(t.system_status)}, not STANDBY"
    if t.home is None:
        return "no home yet (HOME_POSITION)"
    if position(t) is None:
        return "no position estimate (GLOBAL_POSITION_INT)"
    return None
