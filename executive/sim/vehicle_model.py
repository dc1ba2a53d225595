"""ArduCopter-like flight (and PX4's, with ``personality="px4"``): modes, arming, the failsafes, time.

The vehicle's parts are its own modules: its state and configuration (``vehicle_state``), the pack
(``battery``), how it moves (``motion``) and AUTO (``mission_runner``). All times here are simulated seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim import px4
from executive.sim.battery import Battery
from executive.sim.geometry import ne_to
from executive.sim.mission_runner import MissionRunner
from executive.sim.vehicle_state import Config

__all__ = ["MODES", "MODE_NAMES", "Config", "VehicleModel"]  # Config: what the simulator is made with

MODES = {"STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6,
         "CIRCLE": 7, "LAND": 9, "DRIFT": 11, "SPORT": 13, "POSHOLD": 16, "BRAKE": 17,
         "SMART_RTL": 21}
MODE_NAMES = {v: k for k, v in MODES.items()}
POSITION_MODES = {"AUTO", "GUIDED", "LOITER", "RTL", "CIRCLE", "POSHOLD", "BRAKE", "SMART_RTL"}
ARMABLE_MODES = {"STABILIZE", "ACRO", "ALT_HOLD", "GUIDED", "LOITER", "POSHOLD", "DRIFT", "SPORT", "AUTO"}

DISARM_DELAY_S = 10.0  # ArduCopter DISARM_DELAY default
LAND_DISARM_S = 2.0
PX4_HOME_MOVE_M = 1.0  # kMinHomePositionChangeEPH
# ArduCopter's EKF failsafe (FS_EKF_ACTION 1: LAND) once the position variance grows after a GPS
# loss; on SITL 4.1 the LAND came about 8 simulated seconds after SIM_GPS_DISABLE.
EKF_FAILSAFE_S = 8.0


@dataclass
class VehicleModel(MissionRunner, Battery):
    """The whole simulated vehicle: the flight's commands and failsafes over its state, pack, motion and AUTO."""

    @property
    def system_status(self) -> int:
        if not self.booted:
            if self.is_px4:
                return int(mavlink2.MAV_STATE_UNINIT)
            return int(mavlink2.MAV_STATE_BOOT if self.t - self.booted_at < self.cfg.boot_s / 2
                       else mavlink2.MAV_STATE_CALIBRATING)
        return int(mavlink2.MAV_STATE_ACTIVE if self.armed else mavlink2.MAV_STATE_STANDBY)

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
        if self.is_px4 and self.home is not None and not self.flying:
            # PX4's commander, disarmed and landed, moves home to where the vehicle stands once it is more than
            # max(2 eph, 1 m) away (HomePosition::update(COM_HOME_EN, !armed && landed)): after an RTL to a
            # rally point, HOME_POSITION is the rally point.
            north, east = ne_to(self.home[0], self.home[1], self.lat, self.lon)
            if math.hypot(north, east) > PX4_HOME_MOVE_M:
                self.home = (self.lat, self.lon, self.home[2])
                self.event("home_moved", lat=self.lat, lon=self.lon)
        return mavlink2.MAV_RESULT_ACCEPTED, "Disarming motors"

    def takeoff(self, alt: float) -> tuple[int, str | None]:
        if not self.armed or self.mode != "GUIDED" or self.flying:
            return mavlink2.MAV_RESULT_FAILED, None
        self._takeoff_alt = max(1.0, alt)
        self._target = (self.lat, self.lon, self._takeoff_alt)
        return mavlink2.MAV_RESULT_ACCEPTED, None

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
        """AP_BattMonitor::check_failsafes and Copter's handler: the level (Battery._battery_level) only rises, and
        its action comes from parameters. Seen on ArduCopter 4.1 SITL with BATT_FS_LOW_ACT 2: "Battery 1 is low
        12.19V used 411 mAh", "Battery Failsafe", RTL.
        """
        level = self._battery_level()
        if level <= self.battery_failsafe:
            return
        self.battery_failsafe = level
        action = int(self.params["BATT_FS_CRT_ACT" if level == 2 else "BATT_FS_LOW_ACT"])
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
        self.vz = self.vn = self.ve = 0.0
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
            elif self._target is not None and (self.flying or (self.mode == "GUIDED" and self._takeoff_alt)):
                self._fly_to(*self._target, dt)
        self._update_landed(dt)
        self._battery(dt)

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
