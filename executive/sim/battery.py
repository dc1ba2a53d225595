"""The simulated pack: what it gives (current by flight phase and wind), what its monitor reports (consumed mAh,
remaining charge, voltage), and the failsafe level its thresholds give (AP_BattMonitor)."""

from __future__ import annotations

from executive.sim.vehicle_state import VehicleState

# Wind (SIM_WIND_SPD, SIM_WIND_DIR), held to ArduCopter 4.1 SITL flying the survey with the wind from the east:
# the mean current grew as 1 + 0.00105 w^2 (w in m/s: +3 % at 5, +11 % at 10, +22 % at 15), and the flight took
# as long up to 10 m/s and 27 % longer at 15, where upwind legs could not hold the cruise speed.
WIND_CURRENT_PER_MPS2 = 0.00105


def below(volts_limit: float, mah_limit: float, since: float | None, now: float, timer: float,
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


class Battery(VehicleState):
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

    def _battery_level(self) -> int:
        """The battery failsafe level its thresholds give now (AP_BattMonitor): 0 none, 1 low, 2 critical. A mAh
        threshold acts at once; a voltage one once it has held for BATT_LOW_TIMER."""
        p = self.params
        remaining_mah, volts, timer = p["BATT_CAPACITY"] - self.consumed_mah, self.voltage, p["BATT_LOW_TIMER"]
        critical, self._crt_volt_since = below(p["BATT_CRT_VOLT"], p["BATT_CRT_MAH"], self._crt_volt_since,
                                               self.t, timer, remaining_mah, volts)
        if critical:
            level = 2
        else:
            low, self._low_volt_since = below(p["BATT_LOW_VOLT"], p["BATT_LOW_MAH"], self._low_volt_since,
                                              self.t, timer, remaining_mah, volts)
            level = 1 if low else 0
        return level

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
