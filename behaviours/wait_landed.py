"""WaitLanded: wait until the vehicle is on the ground."""

from __future__ import annotations

from executive.ports import Port

from behaviours.base import Leaf, Status


class WaitLanded(Leaf):
    """Waits for touchdown: EXTENDED_SYS_STATE landed_state ON_GROUND, or,
    where the autopilot does not send it, disarmed or below 0.5 m.

    Reads ``telemetry``. Writes nothing.

    RUNNING: in the air. SUCCESS: on the ground. FAILURE: ``timeout_s``.
    """

    ports = (Port("timeout_s", float, 900.0, "give up after this long (0: never)", minimum=0.0),)

    def initialise(self) -> None:
        self._started = self.now
        self.feedback_message = "waiting for touchdown"

    def update(self) -> Status:
        t = self.telemetry
        if t.on_ground:
            self.feedback_message = "on the ground"
            return Status.SUCCESS
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"still flying after {self.p.timeout_s:g} s"
            return Status.FAILURE
        return Status.RUNNING
