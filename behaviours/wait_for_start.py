"""WaitForStart: hold the take-off until a program beside bt-exec says go (an input the tree declares)."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from executive.schema.ports import Port, reads


class WaitForStart(Leaf):
    """Waits, before anything is uploaded or armed, until a boolean input is true: an input the tree declares
    (``inputs:``), set through the onboard API (``PUT /api/v1/inputs/NAME``). The fleet's coordinator starts
    every vehicle's executive with it first, and sets it on all of them once every one has found its autopilot,
    so that no vehicle flies when another cannot be reached. It commands nothing.

    Reads ``telemetry``, ``start``. Writes nothing.

    RUNNING: the input is false. SUCCESS: it is true. FAILURE: ``timeout_s`` (0: never) passed first.
    """

    ports = (
        reads("start", "start", of=bool, doc="the input that releases the take-off (remap it to the tree's input)"),
        Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self.feedback_message = "waiting for the start"

    def update(self) -> Status:
        if self.bb.start:
            self.feedback_message = "started"
            return Status.SUCCESS
        if self.timed_out(self._started, self.p.timeout_s, "no start was given"):
            return Status.FAILURE
        return Status.RUNNING
