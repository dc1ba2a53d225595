"""How the simulated vehicle moves: climbs and descents at their rates, legs at the cruise speed the wind allows,
and ArduCopter's RTL (PX4's destination rule is px4.rtl_destination)."""

from __future__ import annotations

import math

from executive.sim import px4
from executive.sim.geometry import ne_to, offset
from executive.sim.vehicle_state import VehicleState

RTL_ALT_M = 15.0  # ArduCopter RTL_ALT default, 1500 cm


class Motion(VehicleState):
    def push(self, metres: float, bearing_deg: float = 90.0) -> None:
        """Moved ``metres`` towards ``bearing_deg`` (from north) at once (a gust, a GPS glitch); the autopilot
        then flies back on course."""
        b = math.radians(bearing_deg)
        self.lat, self.lon = offset(self.lat, self.lon, metres * math.cos(b), metres * math.sin(b))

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
            self.vn, self.ve = north / dist * step / dt, east / dist * step / dt
            if step > 0.0:
                self.heading_deg = math.degrees(math.atan2(east, north)) % 360.0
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

    def _rtl_alt_m(self) -> float:
        """What the RTL climbs to first: ArduCopter's RTL_ALT (cm), PX4's RTL_RETURN_ALT (m)."""
        if self.is_px4:
            return self.params.get("RTL_RETURN_ALT", RTL_ALT_M)
        return self.params.get("RTL_ALT", RTL_ALT_M * 100.0) / 100.0

    def _rtl(self, dt: float) -> bool:
        """ArduCopter RTL: climb to RTL_ALT, fly home (or to the nearest rally point), descend, land. True when
        landed."""
        home_lat, home_lon, _ = self.home or (self.cfg.home_lat, self.cfg.home_lon, 0)
        if self._rtl_phase in ("", "climb"):
            self._rtl_phase = "climb"
            if self._climb_to(max(self.alt, self._rtl_alt_m()), dt):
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
