"""WatchUntilLanded: commands nothing, follows the flight to the ground and tells the operator."""

from __future__ import annotations

import logging

from executive.ports import Port
from executive.telemetry import distance_m

from behaviours.base import Leaf, Status

log = logging.getLogger("bt_exec.watch")


def status_line(t) -> str:
    """Mode, armed, battery, altitude and distance from home, for a person."""
    parts = [f"mode {t.mode or '?'}", "armed" if t.armed else "disarmed"]
    parts.append(f"battery {t.battery_remaining_pct:.0f} %" if t.battery_remaining_pct is not None
                 else "battery ?")
    parts.append(f"alt {t.alt_rel_m:.1f} m" if t.alt_rel_m is not None else "alt ?")
    if t.home is not None and t.has_position:
        parts.append(f"{distance_m(*t.home, t.lat_deg, t.lon_deg):.0f} m from home")
    return ", ".join(parts)


class WatchUntilLanded(Leaf):
    """Sends nothing; waits until the vehicle is on the ground and disarmed.

    The handler of a pilot override or of the autopilot's own failsafe:
    whoever took over flies. The executive keeps the operator informed: a
    status line (mode, battery, altitude, distance from home) every
    ``status_interval_s``, and a warning when the battery crosses
    ``battery_low_pct`` and ``battery_critical_pct`` (each once).

    Reads ``telemetry``. Writes nothing.

    RUNNING: flying or armed. SUCCESS: on the ground and disarmed.
    FAILURE: ``timeout_s`` (0: never).
    """

    ports = (
        Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),
        Port("status_interval_s", float, 5.0, "a status line this often while watching (0: none)", minimum=0.0),
        Port("battery_low_pct", float, 25.0, "warn once when the charge falls below this", minimum=0.0,
             maximum=100.0),
        Port("battery_critical_pct", float, 10.0, "warn once when the charge falls below this", minimum=0.0,
             maximum=100.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._next_status = self.now
        self._warned: set[str] = set()
        self.feedback_message = "watching: someone else is flying"

    def update(self) -> Status:
        t = self.telemetry
        if t.on_ground and not t.armed:
            log.info("status: %s", status_line(t))
            self.feedback_message = "on the ground, disarmed"
            return Status.SUCCESS
        pct = t.battery_remaining_pct
        for name, threshold in (("critical", self.p.battery_critical_pct), ("low", self.p.battery_low_pct)):
            if pct is not None and pct < threshold and name not in self._warned:
                self._warned.update({"critical", "low"} if name == "critical" else {"low"})
                log.warning("battery %s: %.0f %% (below %g %%); the executive is not in control", name, pct,
                            threshold)
        if self.p.status_interval_s and t.time >= self._next_status:
            self._next_status = t.time + self.p.status_interval_s
            log.info("status: %s", status_line(t))
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"still flying after {self.p.timeout_s:g} s"
            return Status.FAILURE
        return Status.RUNNING
