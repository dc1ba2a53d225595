"""Disarm: see the vehicle disarmed on the ground."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step
from executive.schema.ports import Port

RETRY_S = 2.0


class Disarm(Leaf):
    """Waits for the vehicle to be disarmed after landing.

    ArduPilot disarms by itself after landing, so nothing is sent for
    ``grace_s``; after that, DISARM is sent (again every 2 s while refused
    or not yet shown), and only while on the ground.

    Reads ``telemetry``. Writes nothing. Acts through the vehicle interface.

    RUNNING: still armed. SUCCESS: disarmed. FAILURE: still armed after ``timeout_s``.
    """

    acts = True
    ports = (
        Port("grace_s", float, 10.0, "let the autopilot disarm by itself first", minimum=0.0),
        Port("timeout_s", float, 60.0, "give up after this long", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._command = RetriedCommand(RETRY_S)
        self._command.not_before(self.now + self.p.grace_s)
        self.cancel_on_halt = [self._command]
        self.feedback_message = "waiting for the autopilot to disarm"

    def update(self) -> Status:
        t = self.telemetry
        if not t.armed:
            self.feedback_message = "disarmed"
            return Status.SUCCESS
        if self.timed_out(self._started, self.p.timeout_s, "still armed"):
            return Status.FAILURE
        if not t.on_ground:
            self.feedback_message = "not on the ground: not disarming"
            return Status.RUNNING
        step = self._command.poll(t.time, self.vehicle.disarm)
        result = self._command.result
        if step in (Step.REFUSED, Step.GAVE_UP) and result is not None:
            self.feedback_message = f"disarm refused: {result.name}"
        elif step is Step.PENDING and self._command.request is not None and not self._command.request.finished:
            self.feedback_message = "disarming"
        return Status.RUNNING
