"""The tick's copy of the telemetry: what every behaviour in one tick sees (:mod:`executive.mavlink.telemetry`
keeps the live store it is taken from)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

ARMING_REFUSALS = ("PreArm", "Arm:", "Arming denied", "Preflight Fail")

@dataclass(frozen=True)
class Snapshot:
    """One consistent copy of the telemetry, taken before a tick.

    ``None`` means "never received". Times are ``time.monotonic()`` seconds.
    """

    time: float = 0.0
    # Link and identity (HEARTBEAT)
    link_ok: bool = False
    heartbeat_age_s: float = math.inf
    heartbeats: int = 0
    link_outages: int = 0
    autopilot_reboots: int = 0  # times its time since boot went back (GLOBAL_POSITION_INT.time_boot_ms)
    bad_frames: int = 0  # frames pymavlink could not take (CRC, length, noise before a start byte)
    target_system: int | None = None
    target_component: int | None = None
    mav_autopilot: int | None = None  # HEARTBEAT.autopilot (MAV_AUTOPILOT): executive.autopilots tells which
    vehicle_type: int | None = None
    system_status: int | None = None
    base_mode: int = 0
    custom_mode: int | None = None
    mode: str | None = None
    armed: bool = False
    # SYS_STATUS / BATTERY_STATUS
    battery_voltage_v: float | None = None
    battery_current_a: float | None = None
    battery_remaining_pct: float | None = None
    sensors_present: int = 0
    sensors_enabled: int = 0
    sensors_health: int = 0
    # GLOBAL_POSITION_INT
    lat_deg: float | None = None
    lon_deg: float | None = None
    alt_msl_m: float | None = None
    alt_rel_m: float | None = None
    position_time: float | None = None
    # The autopilot's own seconds since boot (GLOBAL_POSITION_INT.time_boot_ms): the flight's clock, also where
    # the autopilot runs faster than the machine's (SITL's and the simulator's --speedup)
    autopilot_time_s: float | None = None
    # GPS_RAW_INT
    gps_fix_type: int | None = None
    satellites_visible: int | None = None
    # HOME_POSITION
    home_lat_deg: float | None = None
    home_lon_deg: float | None = None
    home_alt_msl_m: float | None = None
    # EXTENDED_SYS_STATE
    landed_state: int | None = None
    # EKF_STATUS_REPORT (ArduPilot)
    ekf_flags: int | None = None
    # MISSION_CURRENT / MISSION_ITEM_REACHED
    mission_current_seq: int | None = None
    mission_current_time: float | None = None
    mission_state: int | None = None  # MISSION_CURRENT.mission_state: 2 not started, 3 active, 5 complete (PX4)
    mission_reached: tuple[int, ...] = ()
    # What says whose mission is on board (behaviours.mission_replaced decides): MISSION_CURRENT.total where the
    # autopilot sends it (PX4; ArduPilot from 4.3; 0 for no mission), the "Flight plan received" STATUSTEXTs no
    # upload of ours accounts for (ArduPilot says it on the uploader's link: seen here behind a router), and our
    # own writes to the mission (uploads, MISSION_SET_CURRENT, MISSION_START, the mission's mode), with the time
    # of the last (or of the MISSION_ACK that ended it).
    mission_total: int | None = None
    foreign_plans: int = 0
    own_mission_writes: int = 0
    own_mission_write_time: float | None = None
    own_upload_open: bool = False  # an upload of ours under way (until its MISSION_ACK, or OWN_UPLOAD_OPEN_S)
    own_upload_refused: bool = False  # our last upload was refused or never acked: what is on board is not known
    own_mission_count: int | None = None  # items of our last upload the autopilot accepted
    # COMMAND_ACK / MISSION_ACK (latest, for the log)
    last_command_ack: tuple[int, int] | None = None
    last_mission_ack: tuple[int, int] | None = None
    # STATUSTEXT (most recent last)
    statustext: tuple[str, ...] = ()

    @classmethod
    def of(cls, values: dict[str, Any]) -> Snapshot:
        """``Snapshot(**values)``, less the frozen ``__init__``'s ``object.__setattr__`` for each of its 42 fields
        (the store takes one a tick). A name that is no field is a TypeError, as it is to ``__init__``."""
        if not values.keys() <= _FIELD_DEFAULTS.keys():
            raise TypeError(f"not Snapshot fields: {sorted(values.keys() - _FIELD_DEFAULTS.keys())}")
        snapshot = object.__new__(cls)
        fields = snapshot.__dict__
        fields.update(_FIELD_DEFAULTS)
        fields.update(values)
        return snapshot

    def changed_fields(self, other: Snapshot | None) -> dict[str, Any]:
        """Fields that differ from ``other`` (all of them if it is ``None``)."""
        mine, theirs = self.__dict__, (other.__dict__ if other is not None else None)
        return {name: mine[name] for name in _LOGGED_FIELDS if theirs is None or theirs[name] != mine[name]}

    @property
    def ekf_ok(self) -> bool | None:
        """ArduPilot EKF has attitude, horizontal and vertical position; None if never reported."""
        if self.ekf_flags is None:
            return None
        need = (mavlink.EKF_ATTITUDE | mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_POS_VERT_ABS)
        return (self.ekf_flags & need) == need and not (self.ekf_flags & mavlink.EKF_UNINITIALIZED)

    @property
    def on_ground(self) -> bool:
        """EXTENDED_SYS_STATE says so; without it, disarmed or below 0.5 m relative."""
        if self.landed_state not in (None, mavlink.MAV_LANDED_STATE_UNDEFINED):
            return bool(self.landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND)
        return not self.armed or (self.alt_rel_m is not None and self.alt_rel_m < 0.5)

    @property
    def has_position(self) -> bool:
        return self.lat_deg is not None and self.lon_deg is not None

    @property
    def home(self) -> tuple[float, float] | None:
        if self.home_lat_deg is None or self.home_lon_deg is None:
            return None
        return (self.home_lat_deg, self.home_lon_deg)

    def last_prearm(self) -> str | None:
        """The latest line that says why arming is refused, if any.

        ArduPilot: ``PreArm: …`` or ``Arm: …``; PX4: ``Arming denied: …`` or ``Preflight Fail: …``.
        """
        for line in reversed(self.statustext):
            if line.startswith(ARMING_REFUSALS):
                return line
        return None


_FIELD_DEFAULTS = {f.name: f.default for f in dataclasses.fields(Snapshot)}  # each a plain default: no factory

# The fields whose changes are logged: all but the clocks and counters that move with every message.
_LOGGED_FIELDS = tuple(f.name for f in dataclasses.fields(Snapshot) if f.name not in (
    "time", "heartbeat_age_s", "heartbeats", "position_time", "mission_current_time", "autopilot_time_s"))
