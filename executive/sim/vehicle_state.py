"""The simulated vehicle's state: its configuration, every field the flight keeps, and what all of its parts read
(readiness, landed or flying, home, the events it emits, a mode switch).

All times here are simulated seconds. The model emits events (a list of ``(name, fields)``) that the autopilot
turns into messages and the trace.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import px4
from executive.sim.items import Item
from executive.sim.parameters import DEFAULTS


@dataclass
class Config:
    home_lat: float = -30.0720
    home_lon: float = -51.1200
    home_alt_msl: float = 70.0
    boot_s: float = 3.0
    prearm_s: float = 8.0  # "PreArm: Need Alt Estimate" until then
    gps_delay_s: float = 40.0  # 3D fix and EKF position after this (SITL takes ~40 s)
    cruise_mps: float = 10.0
    climb_mps: float = 2.5
    descent_mps: float = 1.5
    land_mps: float = 0.5  # LAND_SPEED below 10 m
    max_airspeed_mps: float = 20.0  # the most the vehicle flies through the air (ANGLE_MAX's lean)
    capacity_ah: float = 5.1
    hover_a: float = 16.0
    climb_extra_a: float = 6.0
    cells: int = 3


@dataclass
class VehicleState:
    cfg: Config = field(default_factory=Config)
    personality: str = "ardupilot"  # or "px4": executive/sim/px4.py says what differs
    t: float = 0.0
    mode: str = "STABILIZE"
    armed: bool = False
    lat: float = 0.0
    lon: float = 0.0
    alt: float = 0.0  # metres above home
    home: tuple[float, float, float] | None = None
    gps_lost: bool = False
    gps_lost_at: float | None = None
    ekf_failsafe: bool = False
    params: dict[str, float] = field(default_factory=lambda: dict(DEFAULTS))
    battery_failsafe: int = 0  # 0 none, 1 low, 2 critical (AP_BattMonitor's level only rises)
    _low_volt_since: float | None = None
    _crt_volt_since: float | None = None
    used_ah: float = 0.0
    current_a: float = 0.0
    vz: float = 0.0
    ground_speed: float = 0.0
    vn: float = 0.0  # this step's velocity over the ground, north and east (m/s)
    ve: float = 0.0
    heading_deg: float = 0.0  # the way it last flew (a copter in AUTO faces its next waypoint: WP_YAW_BEHAVIOR 2)
    landed_state: int = mavlink2.MAV_LANDED_STATE_ON_GROUND
    mission: list[Item] = field(default_factory=list)
    mission_seq: int = 0
    mission_running: bool = False
    _armed_idle_since: float | None = None
    _landed_at: float | None = None
    _hold_until: float | None = None
    _item_started: bool = False
    _reached_sent: bool = False
    _jump_counts: dict[int, int] = field(default_factory=dict)
    _target: tuple[float, float, float] | None = None  # (lat, lon, alt) of GUIDED / hold
    _takeoff_alt: float | None = None
    _rtl_phase: str = ""
    mission_complete: bool = False
    px4_pct: float = 100.0  # PX4's simulated battery: the remaining charge itself
    rally: list[tuple[float, float]] = field(default_factory=list)  # RTL ends at the nearest of these and home
    _rtl_to: tuple[float, float] | None = None
    booted_at: float = 0.0  # simulated time of the last boot (a reboot fault's)
    used_ah_at_boot: float = 0.0  # what the pack had given by then: the battery monitor counts from its boot

    def __post_init__(self) -> None:
        self.lat, self.lon = self.cfg.home_lat, self.cfg.home_lon
        self.events: list[tuple[str, dict[str, Any]]] = []
        if self.is_px4:
            self.mode = "LOITER"  # PX4 is in AUTO.LOITER from boot
            self.params = dict(px4.PARAMS)

    @property
    def is_px4(self) -> bool:
        return self.personality == "px4"

    # -- readiness -----------------------------------------------------------
    @property
    def booted(self) -> bool:
        return self.t - self.booted_at >= self.cfg.boot_s

    @property
    def alt_estimate(self) -> bool:
        return self.t - self.booted_at >= self.cfg.prearm_s

    @property
    def position_ok(self) -> bool:
        return self.t - self.booted_at >= self.cfg.gps_delay_s and not self.gps_lost

    @property
    def gps_fix_type(self) -> int:
        return 3 if self.position_ok else 1

    @property
    def flying(self) -> bool:
        return bool(self.landed_state != mavlink2.MAV_LANDED_STATE_ON_GROUND)

    def home_alt_msl(self) -> float:
        return self.home[2] if self.home else self.cfg.home_alt_msl

    def event(self, name: str, **fields: Any) -> None:
        self.events.append((name, fields))

    def _enter_mode(self, name: str) -> None:
        self.event("mode", mode=name, previous=self.mode)
        self.mode = name
        self._target = (self.lat, self.lon, self.alt)
        self._rtl_phase = "climb" if name == "RTL" else ""
        if name != "AUTO":
            self.mission_running = False
