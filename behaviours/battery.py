"""BatteryLow and BatteryCritical: the battery emergency conditions."""

from __future__ import annotations

from typing import Any

from behaviours.base import Status
from behaviours.emergency import EmergencyCondition
from executive.schema.ports import Port
from executive.tree.blackboard import Emergency

# The thresholds' defaults, also the operator warnings' of WaitLanded (one home for each).
LOW_PCT = 25.0
CRITICAL_PCT = 10.0


class _BatteryBelow(EmergencyCondition):
    """Fires when the battery is below a threshold; latches.

    The remaining-% threshold fires on the first reading below it (the
    autopilot computes it from the charge used, so it does not sag). The
    voltage threshold must hold for ``debounce_s``: voltage sags in a climb.
    Either threshold at 0 is off.

    Reads ``telemetry``, ``emergency``. Writes ``emergency``, ``emergency_detail``.

    SUCCESS: fired (now or earlier in the run). FAILURE: the battery is fine,
    or the vehicle has flown and is disarmed again.
    """

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._below_since: float | None = None

    def update(self) -> Status:
        if self.fired:
            return Status.SUCCESS
        t = self.telemetry
        if self.post_flight(t):
            return Status.FAILURE
        pct = t.battery_remaining_pct
        if self.p.remaining_pct and pct is not None and pct < self.p.remaining_pct:
            self.latch(f"battery {pct:.0f}% < {self.p.remaining_pct:g}%")
            self.feedback_message = f"battery below {self.p.remaining_pct:g}%"
            return Status.SUCCESS
        volts = t.battery_voltage_v
        if self.p.voltage_v and volts is not None and volts < self.p.voltage_v:
            if self._below_since is None:
                self._below_since = t.time
            if t.time - self._below_since >= self.p.debounce_s:
                self.latch(f"battery {volts:.2f} V < {self.p.voltage_v:g} V for {self.p.debounce_s:g} s")
                self.feedback_message = f"battery below {self.p.voltage_v:g} V"
                return Status.SUCCESS
        else:
            self._below_since = None
        self.feedback_message = "battery fine"
        return Status.FAILURE


def _ports(pct: float, volts: float) -> tuple[Port, ...]:
    return (
        Port("remaining_pct", float, pct, "fire below this remaining % (0: off)", minimum=0.0, maximum=100.0),
        Port("voltage_v", float, volts, "fire below this voltage held for debounce_s (0: off)", minimum=0.0),
        Port("debounce_s", float, 2.0, "how long the voltage must stay low", minimum=0.0),
    )


class BatteryLow(_BatteryBelow):
    __doc__ = (_BatteryBelow.__doc__ or "").replace("Fires when", "Battery low (branch ``battery_low``): fires when")
    branch = Emergency.BATTERY_LOW
    ports = _ports(LOW_PCT, 0.0)


class BatteryCritical(_BatteryBelow):
    __doc__ = (_BatteryBelow.__doc__ or "").replace(
        "Fires when", "Battery critical (branch ``battery_critical``): fires when")
    branch = Emergency.BATTERY_CRITICAL
    ports = _ports(CRITICAL_PCT, 0.0)
