"""WatchUntilLanded: commands nothing, follows the flight to the ground."""

from __future__ import annotations

from executive.ports import Port

from behaviours.base import Leaf, Status


class WatchUntilLanded(Leaf):
    """Sends nothing; waits until the vehicle is on the ground and disarmed.

    The handler of a pilot override: whoever took over flies; the executive
    keeps monitoring until the end.

    Reads ``telemetry``. Writes nothing.

    RUNNING: flying or armed. SUCCESS: on the ground and disarmed.
    FAILURE: ``timeout_s`` (0: never).
    """

    ports = (Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),)

    def initialise(self) -> None:
        self._started = self.now
        self.feedback_message = "watching: someone else is flying"

    def update(self) -> Status:
        t = self.telemetry
        if t.on_ground and not t.armed:
            self.feedback_message = "on the ground, disarmed"
            return Status.SUCCESS
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"still flying after {self.p.timeout_s:g} s"
            return Status.FAILURE
        return Status.RUNNING
