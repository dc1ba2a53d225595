"""Disarm: see the vehicle disarmed on the ground."""

from __future__ import annotations

from executive.commands import result_name
from executive.ports import Port

from behaviours.base import Leaf, Status


class Disarm(Leaf):
    """Waits for the vehicle to be disarmed after landing.

    ArduPilot disarms by itself after landing, so nothing is sent for
    ``grace_s``; after that, DISARM is sent, and only while on the ground.

    Reads ``telemetry``, ``vehicle``. Writes nothing.

    RUNNING: still armed. SUCCESS: disarmed. FAILURE: still armed after ``timeout_s``.
    """

    reads = ("telemetry", "vehicle")
    ports = (
        Port("grace_s", float, 10.0, "let the autopilot disarm by itself first", minimum=0.0),
        Port("timeout_s", float, 60.0, "give up after this long", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._request = None
        self._next_try = self.now + self.p.grace_s
        self.feedback_message = "waiting for the autopilot to disarm"

    def update(self) -> Status:
        t = self.telemetry
        if not t.armed:
            self.feedback_message = "disarmed"
            return Status.SUCCESS
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"still armed after {self.p.timeout_s:g} s"
            return Status.FAILURE
        if not t.on_ground:
            self.feedback_message = "not on the ground: not disarming"
            return Status.RUNNING
        if self._request is not None and self._request.finished:
            if not self._request.accepted:
                self.feedback_message = f"disarm refused: {result_name(self._request.result)}"
            self._request = None
        if self._request is None and t.time >= self._next_try:
            self._request = self.vehicle.disarm()
            self._next_try = t.time + 2.0
            self.feedback_message = "disarming"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and getattr(self, "_request", None) is not None:
            self._request.cancel()
