"""The simulated vehicle in AUTO: starting a mission, the current item, flying each item kind, reaching and
advancing (ArduCopter's way, and PX4's where it differs)."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sim.items import Item, without_position
from executive.sim.motion import Motion

NAV_WAYPOINT = mavlink2.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_TIME = mavlink2.MAV_CMD_NAV_LOITER_TIME
NAV_RTL = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
NAV_LAND = mavlink2.MAV_CMD_NAV_LAND
NAV_TAKEOFF = mavlink2.MAV_CMD_NAV_TAKEOFF
NAV_DELAY = mavlink2.MAV_CMD_NAV_DELAY
DO_JUMP = mavlink2.MAV_CMD_DO_JUMP
WP_RADIUS_M = 2.0  # WPNAV_RADIUS default, 200 cm


class MissionRunner(Motion):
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

    def _landing_item(self) -> bool:
        if self.mode != "AUTO" or not self.mission_running or self.mission_seq >= len(self.mission):
            return False
        return self.mission[self.mission_seq].command in (NAV_LAND, NAV_RTL)

    def _landing_done(self) -> bool:
        return self.mode in ("LAND", "RTL") or self._landing_item() or \
            (self.mode == "AUTO" and not self.mission_running)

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
