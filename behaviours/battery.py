"""BatteryLow and BatteryCritical: the battery emergency conditions."""

from __future__ import annotations

from executive.ports import Port

from behaviours.base import Leaf, Status
from behaviours.emergency import EMERGENCY_KEYS, FlightPhase, fired, latch


class _BatteryBelow(Leaf):
    """Fires when the battery is below a threshold; latches.

    The remaining-% threshold fires on the first reading below it (the
    autopilot computes it from the charge used, so it does not sag). The
    voltage threshold must hold for ``debounce_s``: voltage sags in a climb.
    Either threshold at 0 is off.

    Reads ``telemetry``, ``emergency``. Writes ``emergency``, ``emergency_detail``.

    SUCCESS: fired (now or earlier in the run). FAILURE: the battery is fine,
    or the vehicle has flown and is disarmed again.
    """

    branch = ""
    reads = ("telemetry",)
    writes = EMERGENCY_KEYS

    def __init__(self, name=None, **params):
        super().__init__(name, **params)
        self._below_since = None
        self._phase = FlightPhase()

    def update(self) -> Status:
        if fired(self.bb, self.branch):
            return Status.SUCCESS
        t = self.telemetry
        if self._phase.post_flight(t):
            return Status.FAILURE
        pct = t.battery_remaining_pct
        if self.p.remaining_pct and pct is not None and pct < self.p.remaining_pct:
            latch(self.bb, self.branch, f"battery {pct:.0f}% < {self.p.remaining_pct:g}%")
            self.feedback_message = f"battery below {self.p.remaining_pct:g}%"
            return Status.SUCCESS
        volts = t.battery_voltage_v
        if self.p.voltage_v and volts is not None and volts < self.p.voltage_v:
            if self._below_since is None:
                self._below_since = t.time
            if t.time - self._below_since >= self.p.debounce_s:
                latch(self.bb, self.branch,
                      f"battery {volts:.2f} V < {self.p.voltage_v:g} V for {self.p.debounce_s:g} s")
                self.feedback_message = f"battery below {self.p.voltage_v:g} V"
                return Status.SUCCESS
        else:
            self._below_since = None
        self.feedback_message = "battery fine"
        return Status.FAILURE


def _ports(pct: float, volts: float):
    return (
        Port("remaining_pct", float, pct, "fire below this remaining % (0: off)", minimum=0.0, maximum=100.0),
        Port("voltage_v", float, volts, "fire below this voltage held for debounce_s (0: off)", minimum=0.0),
        Port("debounce_s", float, 2.0, "how long the voltage must stay low", minimum=0.0),
    )


class BatteryLow(_BatteryBelow):
    __doc__ = _BatteryBelow.__doc__.replace("Fires when", "Battery low (branch ``battery_low``): fires when")
    branch = "battery_low"
    ports = _ports(25.0, 0.0)


class BatteryCritical(_BatteryBelow):
    __doc__ = _BatteryBelow.__doc__.replace("Fires when", "Battery critical (branch ``battery_critical``): fires when")
    branch = "battery_critical"
    ports = _ports(10.0, 0.0)
