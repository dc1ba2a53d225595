"""What RTL and LAND share as emergency actions."""

from __future__ import annotations

from executive.ports import Port
from executive.vehicle import RELINQUISHED

from behaviours.base import Leaf, Status

RETRY_S = 2.0


class ModeAction(Leaf):
    """Switches to the mode for ``role`` and holds until landed and disarmed.

    Nothing is commanded on the ground: before take-off the run just ends
    (the mission branch never arms), after landing there is nothing to do.
    A refused mode change is asked again every 2 s; after ``relinquish`` it
    only watches.
    """

    role = ""
    reads = ("telemetry", "vehicle")
    ports = (Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),)

    def initialise(self) -> None:
        self._started = self.now
        self._request = None
        self._next_try = self.now
        self.feedback_message = f"emergency {getattr(self.vehicle.modes, self.role)}"

    def update(self) -> Status:
        t = self.telemetry
        mode = getattr(self.vehicle.modes, self.role)
        if t.on_ground:
            if not t.armed:
                self.feedback_message = "on the ground, disarmed"
                return Status.SUCCESS
            self.feedback_message = "on the ground, waiting for the autopilot to disarm"
            return Status.RUNNING
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"{mode}: still flying after {self.p.timeout_s:g} s"
            return Status.FAILURE
        if not t.link_ok:
            return Status.RUNNING
        req = self._request
        if req is not None and req.finished:
            if req.result == RELINQUISHED:
                self.feedback_message = f"{mode}: executive not in control, watching"
            elif not req.accepted:
                self.feedback_message = f"{mode} refused, asking again"
            self._request = None
        if self._request is None and t.mode != mode and t.time >= self._next_try:
            self._request = self.vehicle.set_mode(mode)
            self._next_try = t.time + RETRY_S
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and getattr(self, "_request", None) is not None:
            self._request.cancel()
