"""Arm: put the vehicle in its arming mode, then arm, retrying while pre-arm checks fail."""

from __future__ import annotations

import logging

from executive.commands import TIMEOUT, result_name
from executive.ports import Port
from executive.telemetry import mavlink
from executive.vehicle import RELINQUISHED

from behaviours.base import Leaf, Status

log = logging.getLogger("bt_exec.behaviours")

RETRYABLE = (mavlink.MAV_RESULT_TEMPORARILY_REJECTED, mavlink.MAV_RESULT_FAILED, TIMEOUT)


class Arm(Leaf):
    """Arms the vehicle under executive control.

    First the arming mode (ArduPilot GUIDED, PX4 LOITER), and only once its
    COMMAND_ACK is ACCEPTED: a real ArduCopter accepts arming in STABILIZE
    before its position estimate is ready and then disarms by itself. Then
    MAV_CMD_COMPONENT_ARM_DISARM. A TEMPORARILY_REJECTED or FAILED answer (or
    none) is retried every ``retry_interval_s``, with the autopilot's latest
    ``PreArm:`` STATUSTEXT as the reason, until ``timeout_s``. Start the
    mission right after: ArduCopter disarms an idle armed vehicle after 10 s.

    Reads ``telemetry``, ``vehicle``. Writes nothing.

    RUNNING: changing mode, arming, or waiting to retry. SUCCESS: arming
    ACCEPTED (the autopilot arms before it answers). FAILURE: DENIED/UNSUPPORTED, or not
    armed after ``timeout_s`` (the feedback keeps the last refusal).
    """

    reads = ("telemetry", "vehicle")
    ports = (
        Port("timeout_s", float, 60.0, "give up after this long", minimum=0.0),
        Port("retry_interval_s", float, 2.0, "wait between refused attempts", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._step = "mode"
        self._request = None
        self._retry_at = self.now
        self._refusal = ""
        self._refused = ""
        self._prearm = None
        self.feedback_message = f"setting {self.vehicle.modes.arm}"

    def update(self) -> Status:
        t = self.telemetry
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"not armed after {self.p.timeout_s:g} s: {self._refusal or 'no answer'}"
            return Status.FAILURE
        if self._request is None:
            if t.time < self._retry_at:
                # The PreArm text may trail the refusal by a message or two.
                prearm = t.last_prearm()
                if prearm and self._refused and prearm != self._prearm:
                    self._prearm = prearm
                    self._refusal = self.feedback_message = f"{self._refused} ({prearm})"
                    log.info("%s", self._refusal)
                return Status.RUNNING
            if self._step == "mode":
                self._request = self.vehicle.set_mode(self.vehicle.modes.arm)
            elif self._step == "arm":
                self._request = self.vehicle.arm()
            return Status.RUNNING
        req = self._request
        if not req.finished:
            return Status.RUNNING
        self._request = None
        if req.accepted:
            if self._step == "mode":
                self._step = "arm"
                self.feedback_message = "arming"
                return Status.RUNNING
            # ArduPilot and PX4 arm before they answer ACCEPTED; the heartbeat
            # follows within a second, too late for an idle-disarm timer.
            self.feedback_message = "armed"
            return Status.SUCCESS
        what = f"{self.vehicle.modes.arm} refused" if self._step == "mode" else "arming refused"
        if req.result == RELINQUISHED:
            self.feedback_message = "not in control of the vehicle"
            return Status.FAILURE
        if req.result not in RETRYABLE:
            self.feedback_message = f"{what}: {result_name(req.result)}"
            return Status.FAILURE
        self._prearm = t.last_prearm()
        self._refused = f"{what}: {result_name(req.result)}"
        self._refusal = self._refused + (f" ({self._prearm})" if self._prearm else "")
        log.info("%s; retrying in %g s", self._refusal, self.p.retry_interval_s)
        self.feedback_message = self._refusal
        self._retry_at = t.time + self.p.retry_interval_s
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self._request is not None:
            self._request.cancel()
