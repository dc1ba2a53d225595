"""The ``timeout`` node kind: py_trees' Timeout on the flight's own clock."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from executive.schema import clock


class Timeout(py_trees.decorators.Timeout):
    """FAILURE when the child is still RUNNING ``duration`` seconds after it started; otherwise the child's status.

    py_trees' own Timeout reads ``time.monotonic()``: on the stepped clock (campaign flights) that is the machine's
    time, so whether it fired would hang on the CPU's speed and the flight would not repeat. This one reads
    :mod:`executive.schema.clock`, the time the runner, the link and the simulator read.
    """

    def initialise(self) -> None:
        self.finish_time = clock.monotonic() + self.duration
        self.feedback_message = f"up to {self.duration:g} s"

    def update(self) -> Status:
        if self.decorated.status == Status.RUNNING and clock.monotonic() > self.finish_time:
            self.feedback_message = f"timed out after {self.duration:g} s"
            self.decorated.stop(Status.INVALID)
            return Status.FAILURE
        self.feedback_message = (f"up to {self.duration:g} s" if self.decorated.status == Status.RUNNING
                                 else "child finished before the timeout")
        return self.decorated.status
