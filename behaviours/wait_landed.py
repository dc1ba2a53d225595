"""WaitLanded: wait until the vehicle is on the ground (and, if asked, disarmed), telling the operator."""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from behaviours.base import Leaf, Status
from behaviours.battery import CRITICAL_PCT, LOW_PCT
from executive.mission.geodesy import distance_m
from executive.schema.ports import Port

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot

log = logging.getLogger("bt_exec.watch")


def status_line(t: Snapshot) -> str:
    """Mode, armed, battery, altitude and distance from home, for a person."""
    parts = [f"mode {t.mode or '?'}", "armed" if t.armed else "disarmed"]
    parts.append(f"battery {t.battery_remaining_pct:.0f} %" if t.battery_remaining_pct is not None
                 else "battery ?")
    parts.append(f"alt {t.alt_rel_m:.1f} m" if t.alt_rel_m is not None else "alt ?")
    if t.home is not None and t.lat_deg is not None and t.lon_deg is not None:
        parts.append(f"{distance_m(*t.home, t.lat_deg, t.lon_deg):.0f} m from home")
    return ", ".join(parts)


class WaitLanded(Leaf):
    """Sends nothing; waits for touchdown: EXTENDED_SYS_STATE landed_state
    ON_GROUND, or, where the autopilot does not send it, disarmed or below 0.5 m.

    With ``until_disarmed`` it also waits for the disarm. With ``report`` it
    keeps the operator informed while someone else flies (the handler of a
    pilot override or of the autopilot's own failsafe): a status line (mode,
    battery, altitude, distance from home) every ``status_interval_s``, and a
    warning when the battery crosses ``battery_low_pct`` and
    ``battery_critical_pct`` (each once).

    Reads ``telemetry``. Writes nothing.

    RUNNING: in the air (or armed, with ``until_disarmed``). SUCCESS: on the
    ground (and disarmed). FAILURE: ``timeout_s`` (0: never).
    """

    ports = (
        Port("timeout_s", float, 900.0, "give up after this long (0: never)", minimum=0.0),
        Port("until_disarmed", bool, False, "succeed only once disarmed as well"),
        Port("report", bool, False, "status lines and battery warnings for the operator"),
        Port("status_interval_s", float, 5.0, "with report: a status line this often", minimum=0.1),
        Port("battery_low_pct", float, LOW_PCT, "with report: warn once below this charge", minimum=0.0,
             maximum=100.0),
        Port("battery_critical_pct", float, CRITICAL_PCT, "with report: warn once below this charge",
             minimum=0.0, maximum=100.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._next_status = self.now
        self._warned: set[str] = set()
        self.feedback_message = "watching: someone else is flying" if self.p.report else "waiting for touchdown"

    def update(self) -> Status:
        t = self.telemetry
        if t.on_ground and (not t.armed or not self.p.until_disarmed):
            if self.p.report:
                log.info("status: %s", status_line(t))
            self.feedback_message = "on the ground, disarmed" if not t.armed else "on the ground"
            return Status.SUCCESS
        if self.p.report:
            self._tell(t)
        if self.timed_out(self._started, self.p.timeout_s, "still flying"):
            return Status.FAILURE
        return Status.RUNNING

    def _tell(self, t: Snapshot) -> None:
        pct = t.battery_remaining_pct
        for name, threshold in (("critical", self.p.battery_critical_pct), ("low", self.p.battery_low_pct)):
            if pct is not None and pct < threshold and name not in self._warned:
                self._warned.update({"critical", "low"} if name == "critical" else {"low"})
                log.warning("battery %s: %.0f %% (below %g %%); the executive is not in control", name, pct,
                            threshold)
        if t.time >= self._next_status:
            self._next_status = t.time + self.p.status_interval_s
            log.info("status: %s", status_line(t))
