"""PayloadRelease: drop the payload, with the gripper or a servo."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.sdk import CommandResult, Leaf, Port, RetriedCommand, Status, Step, writes

if TYPE_CHECKING:  # a name for the annotations only: the plugin loads with every bt-exec command
    from executive.sdk import CommandHandle

RETRY_S = 1.0
GRIPPER_RELEASE = 0  # MAV_CMD_DO_GRIPPER param2: GRIPPER_ACTION_RELEASE


class PayloadRelease(Leaf):
    """Releases the payload once: MAV_CMD_DO_GRIPPER (``method: gripper``, param2 GRIPPER_ACTION_RELEASE; on
    ArduPilot the gripper needs GRIP_ENABLE 1) or MAV_CMD_DO_SET_SERVO (``method: servo``: the servo output to
    a PWM). Asked again every second while the autopilot answers TEMPORARILY_REJECTED; only in the air, unless
    ``on_ground`` allows it.

    Reads ``telemetry``. Writes ``payload_released``. Acts through the vehicle interface.

    RUNNING: asking. SUCCESS: the COMMAND_ACK is ACCEPTED. FAILURE: refused (the result is in the feedback),
    the executive is not in control, the vehicle is on the ground, or ``timeout_s`` passed.
    """

    acts = True
    ports = (
        Port("method", str, "servo", "gripper: DO_GRIPPER; servo: DO_SET_SERVO", choices=("gripper", "servo")),
        Port("gripper", int, 1, "the gripper instance (DO_GRIPPER param1)", minimum=1, maximum=8),
        Port("servo", int, 9, "the servo output (DO_SET_SERVO param1)", minimum=1, maximum=32),
        Port("pwm", int, 1900, "the PWM that opens the release (µs)", minimum=800, maximum=2200),
        Port("on_ground", bool, False, "also release on the ground (bench tests)"),
        Port("timeout_s", float, 10.0, "give up after this long", minimum=0.0),
        writes("released", "payload_released", of=bool, doc="true once the autopilot accepted the release"),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._command = RetriedCommand(RETRY_S, retry_on=frozenset({CommandResult.TEMPORARILY_REJECTED}))
        self.cancel_on_halt = [self._command]
        self.bb.released = False
        self.feedback_message = f"releasing ({self.p.method})"

    def _send(self) -> CommandHandle:
        if self.p.method == "gripper":
            return self.vehicle.command(mavlink.MAV_CMD_DO_GRIPPER, self.p.gripper, GRIPPER_RELEASE)
        return self.vehicle.command(mavlink.MAV_CMD_DO_SET_SERVO, self.p.servo, self.p.pwm)

    def update(self) -> Status:
        t = self.telemetry
        if t.on_ground and not self.p.on_ground:
            self.feedback_message = "on the ground: not released"
            return Status.FAILURE
        if self.timed_out(self._started, self.p.timeout_s, "release not accepted"):
            return Status.FAILURE
        step = self._command.poll(t.time, self._send)
        if step is Step.ACCEPTED:
            self.bb.released = True
            self.feedback_message = "released"
            return Status.SUCCESS
        if step is Step.GAVE_UP:
            result = self._command.result
            self.feedback_message = f"release refused: {result.name if result is not None else '?'}"
            return Status.FAILURE
        return Status.RUNNING
