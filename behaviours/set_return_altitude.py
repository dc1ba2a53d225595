"""SetReturnAltitude: the autopilot's RTL altitude set, and confirmed, before arming."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from executive.mavlink.parameters import ParamResult
from executive.schema.ports import Port
from executive.tree.registry import LeafRole


class SetReturnAltitude(Leaf):
    """Sets the altitude above home the autopilot's own RTL climbs to before it flies home: ArduCopter RTL_ALT
    (cm), PX4 RTL_RETURN_ALT (m). Read, and where it differs set with PARAM_SET and confirmed by its
    PARAM_VALUE; a value that is right already is never written. Every RTL then comes home there or higher: the
    executive's emergency returns, the mission's RTL item, and the autopilot's own failsafes (a vehicle higher
    than it returns at its own altitude; near home PX4's RTL_CONE_ANG may return lower). A fleet gives each
    vehicle its layer, so that vehicles returning at once do not share one level.

    ``altitude_m`` 0 leaves the autopilot's own parameter alone (nothing is read or written).

    Reads ``telemetry``. Writes nothing. Acts through the vehicle interface.

    RUNNING: reading or writing. SUCCESS: the autopilot holds that altitude (or none was asked). FAILURE: the
    parameter refused (the autopilot kept its own value) or unanswered, or the autopilot is one whose RTL
    altitude bt-exec does not know.
    """

    acts = True
    roles = (LeafRole.RETURN_ALTITUDE,)  # a mission whose RTL altitude is above its fence's ceiling is refused
    ports = (Port("altitude_m", float, 0.0, "RTL altitude above home; 0: the autopilot's own", minimum=0.0),)

    def initialise(self) -> None:
        self._request = None
        altitude = self.p.altitude_m
        if not altitude:
            self.feedback_message = "RTL altitude: the autopilot's own"
            return
        parameter = self.vehicle.flavour.return_altitude
        if parameter is None:
            self.feedback_message = (f"{self.vehicle.flavour}: no RTL altitude parameter bt-exec knows, "
                                     f"so {altitude:g} m cannot be set")
            return
        self._request = self.vehicle.parameter(parameter.name, parameter.value(altitude))
        self.cancel_on_halt = [self._request]
        self.feedback_message = f"setting the RTL altitude to {altitude:g} m ({parameter.name})"

    def update(self) -> Status:
        r = self._request
        if r is None:
            return Status.FAILURE if self.p.altitude_m else Status.SUCCESS
        if not r.finished:
            return Status.RUNNING
        if r.result not in (ParamResult.WRITTEN, ParamResult.UNCHANGED):
            held = f", it holds {r.value_now:g}" if r.value_now is not None else ""
            self.feedback_message = f"parameter {r.name}: {r.result}{held}"
            return Status.FAILURE
        done = "set" if r.result is ParamResult.WRITTEN else "already"
        self.feedback_message = f"RTL altitude {self.p.altitude_m:g} m: {r.name} {done} {r.value_now:g}"
        return Status.SUCCESS
