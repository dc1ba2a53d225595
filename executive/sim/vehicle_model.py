"""ArduCopter-like flight (and PX4's, with ``personality="px4"``): modes, arming, kinematics, battery, missions.

All times here are simulated seconds. The model emits events (a list of
``(name, fields)``) that the autopilot turns into messages and the trace.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import px4
from executive.sim.geometry import ne_to, offset
from executive.sim.items import Item, without_position
from executive.sim.parameters import DEFAULTS

MODES = {"STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
         "CIRCLE": 7, "LAND": 9, "DRIFT": 11, "SPORT": 13, "POSHOLD": 16, "BRAKE": 17,
         "SMART_RTL": 21}
MODE_NAMES = {v: k for k, v in MODES.items()}
POSITION_MODES = {"AUTO", "GUIDED", "LOITER", "RTL", "CIRCLE", "POSHOLD", "BRAKE", "SMART_RTL"}
ARMABLE_MODES = {"STABILIZE", "ACRO", "ALT_HOLD", "GUIDED", "LOITER", "POSHOLD", "DRIFT", "SPORT", "AUTO"}

NAV_WAYPOINT = mavlink2.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_TIME = mavlink2.MAV_CMD_NAV_LOITER_TIME
NAV_RTL = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
NAV_LAND = mavlink2.MAV_CMD_NAV_LAND
NAV_TAKEOFF = mavlink2.MAV_CMD_NAV_TAKEOFF
NAV_DELAY = mavlink2.MAV_CMD_NAV_DELAY
DO_JUMP = mavlink2.MAV_CMD_DO_JUMP

RTL_ALT_M = 15.0  # ArduCopter RTL_ALT default, 1500 cm
DISARM_DELAY_S = 10.0  # ArduCopter DISARM_DELAY default
LAND_DISARM_S = 2.0
WP_RADIUS_M = 2.0  # WPNAV_RADIUS default, 200 cm
# ArduCopter's EKF failsafe (FS_EKF_ACTION 1: LAND) once the position variance grows after a GPS
# loss; on SITL 4.1 the LAND came about 8 simulated seconds after SIM_GPS_DISABLE.
EKF_FAILSAFE_S = 8.0
# Wind (SIM_WIND_SPD, SIM_WIND_DIR), held to ArduCopter 4.1 SITL flying the survey with the wind from the east:
# the mean current grew as 1 + 0.00105 w^2 (w in m/s: +3 % at 5, +11 % at 10, +22 % at 15), and the flight took
# as long up to 10 m/s and 27 % longer at 15, where upwind legs could not hold the cruise speed.
WIND_CURRENT_PER_MPS2 = 0.00105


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


def _below(volts_limit: float, mah_limit: float, since: float | None, now: float, timer: float,
           remaining_mah: float, volts: float) -> tuple[bool, float | None]:
    """One battery failsafe level (AP_BattMonitor): (below it, since when the voltage has been low). A mAh limit
    acts at once; a voltage one once it has held for ``timer``; either at 0 is off."""
    if mah_limit > 0 and remaining_mah < mah_limit:
        return True, since
    if volts_limit > 0 and volts < volts_limit:
        if since is None:
            return timer <= 0, now
        return now - since >= timer, since
    return False, None


@dataclass
class VehicleModel:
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

    @property
    def system_status(self) -> int:
        if not self.booted:
            if self.is_px4:
                return int(mavlink2.MAV_STATE_UNINIT)
            return int(mavlink2.MAV_STATE_BOOT if self.t - self.booted_at < self.cfg.boot_s / 2
                       else mavlink2.MAV_STATE_CALIBRATING)
        return int(mavlink2.MAV_STATE_ACTIVE if self.armed else mavlink2.MAV_STATE_STANDBY)

    @property
    def remaining_pct(self) -> float:
        """What the battery monitor reports: consumed mAh against BATT_CAPACITY, as ArduPilot reads it."""
        if self.is_px4:
            return self.px4_pct
        capacity = self.params["BATT_CAPACITY"]
        if capacity <= 0:
            return 0.0
        return float(min(100.0, max(0.0, 100.0 * (1.0 - self.consumed_mah / capacity))))

    @property
    def consumed_mah(self) -> float:
        """What the battery monitor has counted since its boot (ArduPilot's analog monitor integrates the
        current from boot: after a reboot a half-used pack reads full)."""
        return (self.used_ah - self.used_ah_at_boot) * 1000.0

    @property
    def voltage(self) -> float:
        if self.is_px4:  # SIH's 4-cell pack: 16.2 V full, 15.3 V at 50 %
            return 14.4 + 1.8 * self.px4_pct / 100.0
        # 4.2 V/cell full, 3.5 V/cell empty, plus sag under load (pack resistance ~20 mOhm).
        soc = max(0.0, 1.0 - self.used_ah / self.cfg.capacity_ah)  # the physical pack
        return self.cfg.cells * (3.5 + 0.7 * soc) - 0.02 * self.current_a

    def home_alt_msl(self) -> float:
        return self.home[2] if self.home else self.cfg.home_alt_msl

    def event(self, name: str, **fields: Any) -> None:
        self.events.append((name, fields))

    # -- commands (return (MAV_RESULT, statustext or None)) -----------------------
    def set_mode(self, name: str) -> tuple[int, str | None]:
        if self.is_px4:
            return self._set_px4_mode(name)
        if name not in MODES:
            return mavlink2.MAV_RESULT_UNSUPPORTED, None
        if name in POSITION_MODES and not self.position_ok:
            return mavlink2.MAV_RESULT_FAILED, "Flight mode change failed"
        if name == self.mode:
            return mavlink2.MAV_RESULT_ACCEPTED, None
        self._enter_mode(name)
        if name == "AUTO" and self.armed and self.flying and self.mission and not self.mission_complete:
            self._start_running(max(1, self.mission_seq))  # ModeAuto::init in the air: the mission resumes
        return mavlink2.MAV_RESULT_ACCEPTED, None

    def _set_px4_mode(self, name: str) -> tuple[int, str | None]:
        """``name`` is the mode flown (px4.FLOWN_AS); PX4's own names are the autopilot's business."""
        if name not in px4.PX4_NAME:
            return mavlink2.MAV_RESULT_UNSUPPORTED, None
        if not self.position_ok:
            text = f"Switching to {px4.PX4_NAME[name].title()} is currently not available"
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, text
        if name != self.mode:
            self._enter_mode(name)
        if name == "AUTO" and self.armed and self.mission and not self.mission_running and not self.mission_complete:
            self._start_running(self.mission_seq)  # PX4 flies the mission as soon as it is in AUTO.MISSION
        if name == "TAKEOFF" and self.armed and not self.flying:
            self._takeoff_alt = self.params.get("MIS_TAKEOFF_ALT", px4.MIS_TAKEOFF_ALT_M)
            self._target = (self.lat, self.lon, self._takeoff_alt)
        return mavlink2.MAV_RESULT_ACCEPTED, None

    def _enter_mode(self, name: str) -> None:
        self.event("mode", mode=name, previous=self.mode)
        self.mode = name
        self._target = (self.lat, self.lon, self.alt)
        self._rtl_phase = "climb" if name == "RTL" else ""
        if name != "AUTO":
            self.mission_running = False

    def arm(self) -> tuple[int, str | None]:
        if self.armed:
            return mavlink2.MAV_RESULT_ACCEPTED, None
        if self.is_px4:
            # Config.prearm_s is PX4's refusal window (~4 s on SITL); the first refusals come without text.
            if self.t < self.cfg.prearm_s or not self.position_ok:
                text = px4.ARMING_DENIED_TEXT if self.t >= self.cfg.prearm_s * px4.ARMING_TEXT_FROM else None
                return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, text
            if self.mode not in px4.ARMABLE:
                return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, "Arming denied: not in a mode that can arm"
            self.armed = True
            self._armed_idle_since = self.t
            self.event("armed", mode=self.mode)
            return mavlink2.MAV_RESULT_ACCEPTED, "Armed by external command"
        if not self.booted:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, None
        if not self.alt_estimate:
            return mavlink2.MAV_RESULT_FAILED, "PreArm: Need Alt Estimate"
        if self.mode not in ARMABLE_MODES:
            return mavlink2.MAV_RESULT_FAILED, "Arm: Mode not armable"
        if self.mode in POSITION_MODES and not self.position_ok:
            return mavlink2.MAV_RESULT_FAILED, "PreArm: GPS 1: Bad fix" if self.gps_lost else \
                "PreArm: Need Position Estimate"
        self.armed = True
        self._armed_idle_since = self.t
        self.home = (self.lat, self.lon, self.cfg.home_alt_msl)
        self.event("armed", mode=self.mode)
        return mavlink2.MAV_RESULT_ACCEPTED, None

    def disarm(self, force: bool = False, reason: str = "command") -> tuple[int, str | None]:
        if not self.armed:
            return mavlink2.MAV_RESULT_ACCEPTED, None
        if self.flying and not force:
            if self.is_px4:
                return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED, "Disarming denied: not landed"
            return mavlink2.MAV_RESULT_FAILED, "Disarm: in flight"
        self.armed = False
        self.mission_running = False
        self._armed_idle_since = None
        self.event("disarmed", reason=reason)
        return mavlink2.MAV_RESULT_ACCEPTED, "Disarming motors"

    def takeoff(self, alt: float) -> tuple[int, str | None]:
        if not self.armed or self.mode != "GUIDED" or self.flying:
            return mavlink2.MAV_RESULT_FAILED, None
        self._takeoff_alt = max(1.0, alt)
        self._target = (self.lat, self.lon, self._takeoff_alt)
        return mavlink2.MAV_RESULT_ACCEPTED, None

    def start_mission(self, first: int = 0) -> tuple[int, str | None]:
        if self.is_px4:  # MAV_CMD_MISSION_START switches to AUTO.MISSION and flies from ``first``
            if not self.armed or not self.mission:
                return mavlink2.MAV_RESULT_DENIED, None
            if self.mode != "AUTO":
                self._enter_mode("AUTO")
            if not self.mission_running:
                self._start_running(first)
            return mavlink2.MAV_RESULT_ACCEPTED, None
        if not self.armed or self.mode != "AUTO" or len(self.mission) < 2:
            return mavlink2.MAV_RESULT_FAILED, None
        if not self.mission_running:  # ArduCopter: a running mission is left running (start_or_resume only if not)
            self._start_running(max(1, first))  # ArduPilot's seq 0 is home
        return mavlink2.MAV_RESULT_ACCEPTED, None

    def _start_running(self, first: int) -> None:
        self.mission_running = True
        self.mission_complete = False
        self._set_current(first)
        self._jump_counts.clear()
        self.event("mission_start", seq=self.mission_seq)

    def set_current(self, seq: int) -> bool:
        if 0 <= seq < len(self.mission):
            self._set_current(seq)
            return True
        return False

    def _set_current(self, seq: int) -> None:
        self.mission_seq = seq
        self._item_started = False
        self._reached_sent = False
        self._hold_until = None
        self.event("mission_current", seq=seq)

    # -- time --------------------------------------------------------------
    def step(self, dt: float) -> None:
        while dt > 1e-9:
            h = min(dt, 0.1)
            self._step(h)
            dt -= h

    def reboot(self) -> None:
        """The autopilot restarts, as at power-on: disarmed in its first mode, no home or position until its EKF
        has one again, the battery monitor counting from zero; the mission and the parameters are in its storage
        and stay. A vehicle in the air falls where it is, its motors stopped."""
        if self.flying:
            self.event("crashed", lat=self.lat, lon=self.lon, alt=round(self.alt, 1))
        self.event("rebooted", armed=self.armed, mode=self.mode)
        self.booted_at = self.t
        self.used_ah_at_boot = self.used_ah
        self.armed = False
        self.mode = "LOITER" if self.is_px4 else "STABILIZE"
        self.alt = self.vz = self.ground_speed = 0.0
        self.landed_state = mavlink2.MAV_LANDED_STATE_ON_GROUND
        self.home = None
        self.mission_running = self.mission_complete = False
        self.mission_seq = 0
        self.gps_lost, self.gps_lost_at, self.ekf_failsafe, self.battery_failsafe = False, None, False, 0
        self._low_volt_since = self._crt_volt_since = None
        self._armed_idle_since = self._landed_at = self._hold_until = None
        self._target, self._takeoff_alt, self._rtl_phase, self._rtl_to = None, None, "", None

    def push_east(self, metres: float) -> None:
        """Moved ``metres`` east at once (a gust, a GPS glitch); the autopilot then flies back on course."""
        self.lon += metres / (111_319.5 * math.cos(math.radians(self.lat)))

    def lose_gps(self) -> None:
        self.gps_lost = True
        self.gps_lost_at = self.t

    def _ekf_failsafe(self) -> None:
        """Without GPS a position mode cannot be held: ArduCopter lands where it is."""
        if self.ekf_failsafe or not self.gps_lost or not self.armed or not self.flying:
            return
        if self.mode in POSITION_MODES and self.t - (self.gps_lost_at or self.t) >= EKF_FAILSAFE_S:
            self.ekf_failsafe = True
            self.event("failsafe", kind="ekf", action="LAND")
            self._enter_mode("LAND")

    def _battery_failsafe_check(self) -> None:
        """AP_BattMonitor::check_failsafes and Copter's handler: thresholds and actions from parameters.

        A mAh threshold acts at once; a voltage one once it has held for BATT_LOW_TIMER. Seen on
        ArduCopter 4.1 SITL with BATT_FS_LOW_ACT 2: "Battery 1 is low 12.19V used 411 mAh",
        "Battery Failsafe", RTL.
        """
        p = self.params
        remaining_mah, volts, timer = p["BATT_CAPACITY"] - self.consumed_mah, self.voltage, p["BATT_LOW_TIMER"]
        critical, self._crt_volt_since = _below(p["BATT_CRT_VOLT"], p["BATT_CRT_MAH"], self._crt_volt_since,
                                                self.t, timer, remaining_mah, volts)
        if critical:
            level = 2
        else:
            low, self._low_volt_since = _below(p["BATT_LOW_VOLT"], p["BATT_LOW_MAH"], self._low_volt_since,
                                               self.t, timer, remaining_mah, volts)
            level = 1 if low else 0
        if level <= self.battery_failsafe:
            return
        self.battery_failsafe = level
        action = int(p["BATT_FS_CRT_ACT" if level == 2 else "BATT_FS_LOW_ACT"])
        self.event("battery_failsafe", level="critical" if level == 2 else "low", voltage=self.voltage,
                   used_mah=self.consumed_mah, action=action)
        if action == 0 or not self.armed:
            return
        if not self.flying:
            self.disarm(reason="battery failsafe on the ground")
            return
        if action == 5:
            self.disarm(force=True, reason="battery failsafe: terminate")
            return
        # 2 RTL, 3 SmartRTL or RTL (no SmartRTL path here: RTL); 1 and 4 land. RTL needs a position.
        target = "RTL" if action in (2, 3) and self.position_ok else "LAND"
        if self.mode == "LAND" or self.mode == target:
            return
        self._enter_mode(target)

    def _step(self, dt: float) -> None:
        self.t += dt
        if not self.is_px4:  # PX4 SITL showed neither failsafe with its defaults
            self._ekf_failsafe()
            self._battery_failsafe_check()
        self.vz = 0.0
        self.ground_speed = 0.0
        if self.armed:
            if self.mode == "AUTO" and self.mission_running:
                self._run_mission(dt)
            elif self.mode == "RTL":
                self._rtl(dt)
            elif self.mode == "LAND":
                self._descend(dt)
            elif self.mode == "TAKEOFF" and self._target is not None:
                self._fly_to(*self._target, dt)
                if abs(self.alt - self._target[2]) < 0.05:
                    self._takeoff_alt = None
                    self._enter_mode("LOITER")  # PX4 holds once its take-off altitude is reached
            elif self.mode == "GUIDED" and self._target is not None and (self.flying or self._takeoff_alt):
                self._fly_to(*self._target, dt)
            elif self.flying and self._target is not None:
                self._fly_to(*self._target, dt)
        self._update_landed(dt)
        self._battery(dt)

    def _battery(self, dt: float) -> None:
        if self.is_px4:
            floor = self.params.get("SIM_BAT_MIN_PCT", 50.0)
            drain = max(1.0, self.params.get("SIM_BAT_DRAIN", 60.0))
            self.px4_pct = max(floor, self.px4_pct - 100.0 / drain * dt) if self.armed else 100.0
        if not self.armed:
            self.current_a = 0.4
        elif not self.flying:
            self.current_a = 2.0
        else:
            wind = self.params.get("SIM_WIND_SPD", 0.0)
            self.current_a = (self.cfg.hover_a + (self.cfg.climb_extra_a if self.vz > 0.1 else 0.0)) \
                * (1.0 + WIND_CURRENT_PER_MPS2 * wind * wind)
        self.used_ah = min(self.cfg.capacity_ah, self.used_ah + self.current_a * dt / 3600.0)

    def _update_landed(self, dt: float) -> None:
        before = self.landed_state
        if self.alt <= 0.0 and self.vz <= 0.0:
            self.alt = 0.0
            self.landed_state = mavlink2.MAV_LANDED_STATE_ON_GROUND
        elif self.vz > 0.1 and self.alt < 2.0:
            self.landed_state = mavlink2.MAV_LANDED_STATE_TAKEOFF
        elif self.vz < -0.1 and (self.mode == "LAND" or self._rtl_phase == "land" or self._landing_item()):
            self.landed_state = mavlink2.MAV_LANDED_STATE_LANDING
        else:
            self.landed_state = mavlink2.MAV_LANDED_STATE_IN_AIR
        on_ground = self.landed_state == mavlink2.MAV_LANDED_STATE_ON_GROUND
        if before != mavlink2.MAV_LANDED_STATE_ON_GROUND and on_ground:
            self._landed_at = self.t
            self._takeoff_alt = None
            self.event("landed", lat=self.lat, lon=self.lon)
        if not self.armed:
            return
        if on_ground and self._landed_at is not None and self.t - self._landed_at >= LAND_DISARM_S \
                and self._landing_done():
            self.disarm(reason="landed")
            self._landed_at = None
            return
        # ArduCopter disarms an armed vehicle left idle on the ground (DISARM_DELAY).
        idle = on_ground and not self._takeoff_alt and not (self.mode == "AUTO" and self.mission_running)
        if not idle:
            self._armed_idle_since = None
        elif self._armed_idle_since is None:
            self._armed_idle_since = self.t
        elif self.t - self._armed_idle_since >= DISARM_DELAY_S:
            self.disarm(reason="auto disarm (idle)")

    def _landing_item(self) -> bool:
        if self.mode != "AUTO" or not self.mission_running or self.mission_seq >= len(self.mission):
            return False
        return self.mission[self.mission_seq].command in (NAV_LAND, NAV_RTL)

    def _landing_done(self) -> bool:
        return self.mode in ("LAND", "RTL") or self._landing_item() or \
            (self.mode == "AUTO" and not self.mission_running)

    # -- motion primitives ---------------------------------------------------------
    def _climb_to(self, alt: float, dt: float) -> bool:
        if abs(self.alt - alt) < 0.05:
            self.alt = alt
            return True
        rate = self.cfg.climb_mps if alt > self.alt else self.cfg.descent_mps
        step = min(abs(alt - self.alt), rate * dt)
        self.vz = step / dt * (1 if alt > self.alt else -1)
        self.alt += step if alt > self.alt else -step
        return abs(self.alt - alt) < 0.05

    def _fly_to(self, lat: float, lon: float, alt: float, dt: float) -> float:
        """Move toward the target; returns the horizontal distance left."""
        if not self.flying and self.alt <= 0.0 and alt > 0.0:
            self._climb_to(alt, dt)  # take off vertically first
            return math.hypot(*ne_to(self.lat, self.lon, lat, lon))
        if self.alt < 2.0 and alt > self.alt:
            self._climb_to(alt, dt)
            return math.hypot(*ne_to(self.lat, self.lon, lat, lon))
        self._climb_to(alt, dt)
        north, east = ne_to(self.lat, self.lon, lat, lon)
        dist = math.hypot(north, east)
        step = min(dist, self._ground_speed_limit(north, east, dist) * dt)
        if dist > 1e-6:
            self.lat, self.lon = offset(self.lat, self.lon, north / dist * step, east / dist * step)
        self.ground_speed = step / dt
        return dist - step

    def _ground_speed_limit(self, north: float, east: float, dist: float) -> float:
        """The cruise speed over the ground, or less where the wind ahead asks more than max_airspeed_mps of
        the air: g along the track u with |g u - W| <= A, W the wind's velocity."""
        wind = self.params.get("SIM_WIND_SPD", 0.0)
        if wind <= 0.0 or dist < 1e-6:
            return self.cfg.cruise_mps
        towards = math.radians(self.params.get("SIM_WIND_DIR", 180.0) + 180.0)  # it comes from SIM_WIND_DIR
        along = (north * math.cos(towards) + east * math.sin(towards)) / dist * wind  # u . W
        room = along * along - wind * wind + self.cfg.max_airspeed_mps ** 2
        return min(self.cfg.cruise_mps, max(0.0, along + math.sqrt(room))) if room > 0 else 0.0

    def _descend(self, dt: float) -> None:
        rate = self.cfg.land_mps if self.alt < 10.0 else self.cfg.descent_mps
        step = min(self.alt, rate * dt)
        self.alt -= step
        self.vz = -step / dt if step else -0.2

    def _rtl(self, dt: float) -> bool:
        """ArduCopter RTL: climb to RTL_ALT, fly home (or to the nearest rally point), descend, land. True when
        landed."""
        home_lat, home_lon, _ = self.home or (self.cfg.home_lat, self.cfg.home_lon, 0)
        if self._rtl_phase in ("", "climb"):
            self._rtl_phase = "climb"
            if self._climb_to(max(self.alt, RTL_ALT_M), dt):
                self._rtl_phase = "return"
                places = [(home_lat, home_lon), *self.rally]
                self._rtl_to = px4.rtl_destination((self.lat, self.lon), places[0], self.rally) if self.is_px4 \
                    else min(places, key=lambda q: math.hypot(
                        q[0] - self.lat, (q[1] - self.lon) * math.cos(math.radians(self.lat))))
            return False
        if self._rtl_phase == "return":
            to = self._rtl_to or (home_lat, home_lon)
            if self._fly_to(to[0], to[1], self.alt, dt) < 0.5:
                self._rtl_phase = "land"
            return False
        self._descend(dt)
        return self.alt <= 0.0

    # -- AUTO ----------------------------------------------------------------
    def _item_target(self, item: Item) -> tuple[float, float, float]:
        lat, lon = item.x / 1e7, item.y / 1e7
        if item.x == 0 and item.y == 0:  # ArduPilot: 0,0 means "here"
            lat, lon = self.lat, self.lon
        alt = item.z
        if item.frame in (mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT):
            alt = item.z - self.home_alt_msl()
        if item.z == 0 and item.command == NAV_WAYPOINT:
            alt = self.alt
        return lat, lon, alt

    def _run_mission(self, dt: float) -> None:
        if self.mission_seq >= len(self.mission):
            self.mission_running = False
            self.event("mission_complete")
            return
        item = self.mission[self.mission_seq]
        if not self._item_started:
            self._item_started = True
            self.event("mission_item", seq=self.mission_seq, command=item.command)
        cmd = item.command
        if cmd == NAV_TAKEOFF:
            alt = self._item_target(item)[2]
            if self._climb_to(max(alt, 1.0), dt):
                self._reached()
                self._advance()
        elif cmd in (NAV_WAYPOINT, NAV_LOITER_TIME):
            lat, lon, alt = self._item_target(item)
            radius = item.param2 if cmd == NAV_WAYPOINT and item.param2 > 0 else WP_RADIUS_M
            hold = item.param1
            if self._hold_until is None:
                left = self._fly_to(lat, lon, alt, dt)
                if left <= radius and abs(self.alt - alt) < 1.0:
                    self._reached()
                    self._hold_until = self.t + max(0.0, hold)
            else:
                self._fly_to(lat, lon, alt, dt)
                if self.t >= self._hold_until:
                    self._advance()
        elif cmd == NAV_LAND:
            lat, lon, _ = self._item_target(item)
            if self._hold_until is None:
                if self._fly_to(lat, lon, self.alt, dt) < 0.5:
                    self._hold_until = self.t
            else:
                self._descend(dt)
                if self.alt <= 0.0 and not self._reached_sent:
                    self._reached()
        elif cmd == NAV_RTL and self.is_px4:
            # PX4's RTL item ends the mission in AUTO.RTL ("Mission finished", "Returning to launch").
            self.mission_running = False
            self.mission_complete = True
            self.event("mission_complete")
            self._enter_mode("RTL")
        elif cmd == NAV_RTL:
            if self._rtl(dt) and not self._reached_sent:
                self._reached()
        elif cmd == NAV_DELAY:
            if self._hold_until is None:
                self._hold_until = self.t + max(0.0, item.param1)
            if self.t >= self._hold_until:
                self._advance()
        elif cmd == DO_JUMP:
            target, repeat = int(item.param1), int(item.param2)
            done = self._jump_counts.get(item.seq, 0)
            if (repeat < 0 or done < repeat) and 0 < target < len(self.mission):
                self._jump_counts[item.seq] = done + 1
                self._set_current(target)
            else:
                self._advance()
        else:
            # DO_ and CONDITION_ items: acknowledged (they were stored) and skipped.
            self._advance()

    def _reached(self) -> None:
        self._reached_sent = True
        self.event("item_reached", seq=self._reported_seq(self.mission_seq) if self.is_px4 else self.mission_seq)

    def _reported_seq(self, seq: int) -> int:
        """PX4 reports an item reached with the seq of the last non-position item after it (DO items, RTL)."""
        last = seq
        while last + 1 < len(self.mission) and without_position(self.mission[last + 1].command):
            last += 1
        return last

    def _advance(self) -> None:
        nxt = self.mission_seq + 1
        if self.is_px4:  # DO items run at the waypoint: they never become current
            while nxt < len(self.mission) and without_position(self.mission[nxt].command) \
                    and self.mission[nxt].command != NAV_RTL:
                nxt += 1
        if nxt >= len(self.mission):
            self.mission_running = False
            self.mission_complete = True
            self._target = (self.lat, self.lon, self.alt)
            self.event("mission_complete")
            if self.is_px4 and self.flying:
                self._enter_mode("LOITER")  # "Mission finished, loitering": PX4 holds, armed
            return
        self._set_current(nxt)
