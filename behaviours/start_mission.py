"""StartMission: mission mode, then MAV_CMD_MISSION_START."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step
from executive.mavlink.commands import CommandResult
from executive.schema.ports import Port, reads
from executive.vehicle.mavlink_vehicle import CommandHandle

# ArduCopter disarms a vehicle armed on the ground that does not take off within DISARM_DELAY (10 s by default).
DISARMED_ITSELF = "an autopilot disarms a vehicle left armed on the ground: ArduCopter after DISARM_DELAY, 10 s"
# MAV_RESULT_TEMPORARILY_REJECTED: "valid, but cannot be executed at this time; retrying later should work". Asked
# again soon: the vehicle sits armed on the ground meanwhile, and DISARM_DELAY is counting.
RETRYABLE = frozenset({CommandResult.TEMPORARILY_REJECTED})
RETRY_S = 0.5


class StartMission(Leaf):
    """Starts the uploaded mission on an armed vehicle.

    Sets the mission mode (ArduPilot AUTO, PX4 MISSION), then sends
    MAV_CMD_MISSION_START; each is checked against its COMMAND_ACK (never a
    MISSION_ACK, which belongs to the mission protocol).

    Attached in the air (``in_flight_at_start``: the mission on board was
    read back and is this one), nothing is commanded: the autopilot flies on
    in whatever mode it is, and the monitoring takes up from MISSION_CURRENT.

    Reads ``telemetry``, ``in_flight_at_start`` (optional). Writes nothing. Acts through the vehicle interface.

    A TEMPORARILY_REJECTED answer is asked again every 0.5 s, within ``timeout_s``.

    RUNNING: waiting for an ack, or to ask again. SUCCESS: both accepted, or attached in the air. FAILURE:
    either refused (other than for now) or unanswered, the vehicle seen disarmed meanwhile, or ``timeout_s``.
    """

    acts = True
    ports = (Port("timeout_s", float, 10.0, "give up after this long", minimum=0.0),
             reads("in_flight", "in_flight_at_start", of=bool, doc="attached in the air: not commanded", optional=True))

    def initialise(self) -> None:
        self._started = self.now
        if self.optional("in_flight"):
            self.feedback_message = f"attached in {self.telemetry.mode}: not commanded"
            return
        self._seen_armed = False
        self._step = "mode"
        self._command = RetriedCommand(RETRY_S, RETRYABLE)
        self.cancel_on_halt = [self._command]
        self._command.poll(self.now, self._send)
        self.feedback_message = f"setting {self.vehicle.modes.mission}"

    def _send(self) -> CommandHandle:
        return self.vehicle.set_mode(self.vehicle.modes.mission) if self._step == "mode" \
            else self.vehicle.start_mission()

    def update(self) -> Status:
        t = self.telemetry
        if self.optional("in_flight"):
            return Status.SUCCESS
        # The HEARTBEAT may not show the arming yet; a disarm after it did is fatal.
        self._seen_armed = self._seen_armed or t.armed
        if self._seen_armed and not t.armed:
            self.feedback_message = f"vehicle disarmed before the mission started ({DISARMED_ITSELF})"
            return Status.FAILURE
        what = self.vehicle.modes.mission if self._step == "mode" else "MISSION_START"
        if self.timed_out(self._started, self.p.timeout_s, f"no answer to {what}"):
            if self._command.result is not None and self._command.result is not CommandResult.ACCEPTED:
                self.feedback_message = f"{what} refused: {self._command.result.name} (for {self.p.timeout_s:g} s)"
            return Status.FAILURE
        step = self._command.poll(t.time, self._send)
        if step is Step.GAVE_UP:
            result = self._command.result
            self.feedback_message = f"{what} refused: {result.name if result is not None else '?'}"
            if not t.armed:  # the HEARTBEAT may never have shown the arming: say what the refusal most likely means
                self.feedback_message += f"; the vehicle is not armed ({DISARMED_ITSELF})"
            return Status.FAILURE
        if step is Step.REFUSED:
            self.feedback_message = f"{what} refused for now: asking again"
            return Status.RUNNING
        if step is not Step.ACCEPTED:
            return Status.RUNNING
        if self._step == "mode":
            self._step = "start"
            self._command = RetriedCommand(RETRY_S, RETRYABLE)
            self.cancel_on_halt = [self._command]
            self._command.poll(t.time, self._send)
            self.feedback_message = "starting the mission"
            return Status.RUNNING
        self.feedback_message = "mission started"
        return Status.SUCCESS
