"""What the autopilot has said so far, kept by the live store (:mod:`executive.mavlink.telemetry`): the
:class:`~executive.mavlink.snapshot.Snapshot` fields it keeps. In a module of its own: only the store makes one,
and a command that never connects (``bt-exec check``) does not build its class."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class HeardTelemetry:
    """What the autopilot has said so far, field by field: the :class:`Snapshot` fields the store keeps (a
    snapshot adds the clocks, the link's state, the items reached and the texts). Same names, types and
    defaults as Snapshot's (tests/executive/mavlink/test_telemetry.py holds them to it)."""

    bad_frames: int = 0
    target_system: int | None = None
    target_component: int | None = None
    mav_autopilot: int | None = None
    vehicle_type: int | None = None
    heartbeats: int = 0
    autopilot_reboots: int = 0
    system_status: int | None = None
    base_mode: int = 0
    custom_mode: int | None = None
    mode: str | None = None
    armed: bool = False
    battery_voltage_v: float | None = None
    battery_current_a: float | None = None
    battery_remaining_pct: float | None = None
    sensors_present: int = 0
    sensors_enabled: int = 0
    sensors_health: int = 0
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_msl_m: float | None = None
    alt_rel_m: float | None = None
    position_time: float | None = None
    autopilot_time_s: float | None = None
    gps_fix_type: int | None = None
    satellites_visible: int | None = None
    home_lat_deg: float | None = None
    home_lon_deg: float | None = None
    home_alt_msl_m: float | None = None
    landed_state: int | None = None
    ekf_flags: int | None = None
    mission_current_seq: int | None = None
    mission_current_time: float | None = None
    mission_state: int | None = None
    mission_total: int | None = None
    foreign_plans: int = 0
    own_mission_writes: int = 0
    own_mission_write_time: float | None = None
    own_upload_refused: bool = False
    own_mission_count: int | None = None
    last_command_ack: tuple[int, int] | None = None
    last_mission_ack: tuple[int, int] | None = None
