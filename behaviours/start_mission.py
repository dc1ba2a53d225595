"""StartMission: mission mode, then MAV_CMD_MISSION_START."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from executive.schema.ports import Port, reads

# ArduCopter disarms a vehicle armed on the ground that does not take off within DISARM_DELAY (10 s by default).
DISARMED_ITSELF = "an autopilot disarms a vehicle left armed on the ground: ArduCopter after DISARM_DELAY, 10 s"


class StartMission(Leaf):
    """Starts the uploaded mission on an armed vehicle.

    Sets the mission mode (ArduPilot AUTO, PX4 MISSION), then sends
    MAV_CMD_MISSION_START; each is checked against its COMMAND_ACK (never a
    MISSION_ACK, which belongs to the mission protocol).

    Attached in the air (``in_flight_at_start``: the mission on board was
    read back and is this one), nothing is commanded: the autopilot flies on
    in whatever mode it is, and the monitoring takes up from MISSION_CURRENT.

    Reads ``telemetry``, ``in_flight_at_start`` (optional). Writes nothing. Acts through the vehicle interface.

    RUNNING: waiting for an ack. SUCCESS: both accepted, or attached in the air. FAILURE: either
    refused or unanswered, the vehicle seen disarmed meanwhile, or ``timeout_s``.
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
        self._request = self.vehicle.set_mode(self.vehicle.modes.mission)
        self.cancel_on_halt = [self._request]
        self.feedback_message = f"setting {self.vehicle.modes.mission}"

    def update(self) -> Status:
        t = self.telemetry
        if self.optional("in_flight"):
            return Status.SUCCESS
        # The HEARTBEAT may not show the arming yet; a disarm after it did is fatal.
        self._seen_armed = self._seen_armed or t.armed
        if self._seen_armed and not t.armed:
            self.feedback_message = f"vehicle disarmed before the mission started ({DISARMED_ITSELF})"
            return Status.FAILURE
        if self.timed_out(self._started, self.p.timeout_s, f"no answer to {self._request.name}"):
            return Status.FAILURE
        req = self._request
        if not req.finished:
            return Status.RUNNING
        if not req.accepted:
            what = self.vehicle.modes.mission if self._step == "mode" else "MISSION_START"
            self.feedback_message = f"{what} refused: {req.result.name if req.result is not None else '?'}"
            if not t.armed:  # the HEARTBEAT may never have shown the arming: say what the refusal most likely means
                self.feedback_message += f"; the vehicle is not armed ({DISARMED_ITSELF})"
            return Status.FAILURE
        if self._step == "mode":
            self._step = "start"
            self._request = self.vehicle.start_mission()
            self.cancel_on_halt = [self._request]
            self.feedback_message = "starting the mission"
            return Status.RUNNING
        self.feedback_message = "mission started"
        return Status.SUCCESS
