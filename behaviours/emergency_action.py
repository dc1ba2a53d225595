"""What RTL and LAND share as emergency actions."""

from __future__ import annotations

from typing import ClassVar

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step
from executive.autopilots.modes import ModeRole
from executive.schema.ports import Port

RETRY_S = 2.0


class ModeAction(Leaf):
    """Switches to the mode for ``mode_role`` and holds until landed and disarmed.

    Nothing is commanded on the ground: before take-off the run just ends
    (the mission branch never arms), after landing there is nothing to do.
    The mode is asked for again every 2 s while refused or not yet shown by
    the HEARTBEAT; after ``relinquish`` it only watches.
    """

    mode_role: ClassVar[ModeRole]
    acts = True
    ports = (Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),)

    def initialise(self) -> None:
        self._started = self.now
        self._command = RetriedCommand(RETRY_S)
        self.cancel_on_halt = [self._command]
        self.feedback_message = f"emergency {self._mode()}"

    def _mode(self) -> str:
        return self.vehicle.modes[self.mode_role]

    def update(self) -> Status:
        t = self.telemetry
        mode = self._mode()
        if t.on_ground:
            if not t.armed:
                self.feedback_message = "on the ground, disarmed"
                return Status.SUCCESS
            self.feedback_message = "on the ground, waiting for the autopilot to disarm"
            return Status.RUNNING
        if self.timed_out(self._started, self.p.timeout_s, f"{mode}: still flying"):
            return Status.FAILURE
        if not t.link_ok:
            return Status.RUNNING
        step = self._command.poll(t.time, lambda: self.vehicle.set_mode(mode), want=t.mode != mode)
        if step is Step.GAVE_UP:
            self.feedback_message = f"{mode}: executive not in control, watching"
        elif step is Step.REFUSED:
            self.feedback_message = f"{mode} refused, asking again"
        return Status.RUNNING
