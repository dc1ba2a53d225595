"""WaitForInput: wait until a program beside bt-exec says so (an input the tree declares)."""

from __future__ import annotations

from executive.sdk import Leaf, Port, Status, reads


class WaitForInput(Leaf):
    """Waits until a boolean input is true: an input the tree declares (``inputs:``), which a program on the
    companion computer sets through the onboard API (``bt-exec input drop_zone_clear true``). It commands
    nothing.

    Reads ``telemetry``, ``input``. Writes nothing.

    RUNNING: the input is false. SUCCESS: it is true. FAILURE: ``timeout_s`` (0: never) passed first.
    """

    ports = (
        reads("input", "input", of=bool, doc="the input to wait for (remap it to the tree's input)"),
        Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self.feedback_message = "waiting for the input"

    def update(self) -> Status:
        if self.bb.input:
            self.feedback_message = "the input is set"
            return Status.SUCCESS
        if self.timed_out(self._started, self.p.timeout_s, "the input was not set"):
            return Status.FAILURE
        return Status.RUNNING
