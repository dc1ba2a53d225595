"""Arm: put the vehicle in its arming mode, then arm, retrying while pre-arm checks fail."""

from __future__ import annotations

import logging

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step, heartbeat_since
from executive.mavlink.commands import CommandResult
from executive.schema.ports import Port, reads

log = logging.getLogger("bt_exec.behaviours")

RETRYABLE = frozenset({CommandResult.TEMPORARILY_REJECTED, CommandResult.FAILED, CommandResult.TIMEOUT})


class Arm(Leaf):
    """Arms the vehicle under executive control.

    First the arming mode (ArduPilot GUIDED, PX4 LOITER), and only once its
    COMMAND_ACK is ACCEPTED: a real ArduCopter accepts arming in STABILIZE
    before its position estimate is ready and then disarms by itself. Then
    MAV_CMD_COMPONENT_ARM_DISARM. A TEMPORARILY_REJECTED or FAILED answer (or
    none) is retried every ``retry_interval_s``, with the autopilot's latest
    ``PreArm:`` STATUSTEXT as the reason, until ``timeout_s``. Start the
    mission right after: ArduCopter disarms an idle armed vehicle after 10 s.
    A step whose effect a HEARTBEAT sent after it shows (the arming mode, armed)
    is done, its COMMAND_ACK lost or not.

    A vehicle armed before the executive started (``in_flight_at_start``) is
    left as it is: nothing is commanded.

    Reads ``telemetry``, ``in_flight_at_start`` (optional). Writes nothing. Acts through the vehicle interface.

    RUNNING: changing mode, arming, or waiting to retry. SUCCESS: already armed at the start, or arming
    ACCEPTED (the autopilot arms before it answers). FAILURE: DENIED/UNSUPPORTED, or not
    armed after ``timeout_s`` (the feedback keeps the last refusal).
    """

    acts = True
    ports = (
        Port("timeout_s", float, 60.0, "give up after this long", minimum=0.0),
        Port("retry_interval_s", float, 2.0, "wait between refused attempts", minimum=0.0),
        reads("in_flight", "in_flight_at_start", of=bool, doc="armed before the executive started: not commanded",
              optional=True),
    )

    def initialise(self) -> None:
        self._started = self._step_at = self.now
        self._arming = False
        self._command = RetriedCommand(self.p.retry_interval_s, RETRYABLE)
        self.cancel_on_halt = [self._command]
        self._refusal = ""
        self._refused = ""
        self._prearm: str | None = None
        self.feedback_message = f"setting {self.vehicle.modes.arm}"

    def update(self) -> Status:
        t = self.telemetry
        if self.optional("in_flight"):
            self.feedback_message = "armed before the executive started: not commanded"
            return Status.SUCCESS
        if self.timed_out(self._started, self.p.timeout_s, "not armed"):
            self.feedback_message += f": {self._refusal or 'no answer'}"
            return Status.FAILURE
        vehicle = self.vehicle
        step = self._command.poll(t.time, vehicle.arm if self._arming else
                                  (lambda: vehicle.set_mode(vehicle.modes.arm)))
        what = "arming refused" if self._arming else f"{vehicle.modes.arm} refused"
        if step in (Step.PENDING, Step.IDLE, Step.REFUSED) and self._command.attempts \
                and heartbeat_since(t, self._step_at) and (t.armed if self._arming else t.mode == vehicle.modes.arm):
            # Its effect in a HEARTBEAT sent after the command: done, its COMMAND_ACK lost (PX4 SITL on a loaded
            # machine answered nothing for 8 s while its HEARTBEAT showed it armed).
            log.info("%s: shown by the HEARTBEAT without an answer; going on",
                     "armed" if self._arming else vehicle.modes.arm)
            self._command.cancel()
            if not self._arming:
                vehicle.mode_shown(vehicle.modes.arm)
            step = Step.ACCEPTED
        if step is Step.ACCEPTED:
            if not self._arming:
                self._arming = True
                self._step_at = t.time
                self._command = RetriedCommand(self.p.retry_interval_s, RETRYABLE)
                self.cancel_on_halt = [self._command]
                self._command.poll(t.time, vehicle.arm)
                self.feedback_message = "arming"
                return Status.RUNNING
            # ArduPilot and PX4 arm before they answer ACCEPTED; the heartbeat
            # follows within a second, too late for an idle-disarm timer.
            self.feedback_message = "armed"
            return Status.SUCCESS
        result = self._command.result
        if step is Step.GAVE_UP:
            if result is CommandResult.NOT_IN_CONTROL:
                self.feedback_message = "not in control of the vehicle"
            else:
                self.feedback_message = f"{what}: {result.name if result is not None else '?'}"
            return Status.FAILURE
        if step is Step.REFUSED and result is not None:
            self._prearm = t.last_prearm()
            self._refused = f"{what}: {result.name}"
            self._refusal = self._refused + (f" ({self._prearm})" if self._prearm else "")
            log.info("%s; retrying in %g s", self._refusal, self.p.retry_interval_s)
            self.feedback_message = self._refusal
        elif step is Step.IDLE:
            # The PreArm text may trail the refusal by a message or two.
            prearm = t.last_prearm()
            if prearm and self._refused and prearm != self._prearm:
                self._prearm = prearm
                self._refusal = self.feedback_message = f"{self._refused} ({prearm})"
                log.info("%s", self._refusal)
        return Status.RUNNING
