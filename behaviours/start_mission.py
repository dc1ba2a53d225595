"""StartMission: mission mode, then MAV_CMD_MISSION_START."""

from __future__ import annotations

from executive.commands import result_name
from executive.ports import Port

from behaviours.base import Leaf, Status


class StartMission(Leaf):
    """Starts the uploaded mission on an armed vehicle.

    Sets the mission mode (ArduPilot AUTO, PX4 MISSION), then sends
    MAV_CMD_MISSION_START; each is checked against its COMMAND_ACK (never a
    MISSION_ACK, which belongs to the mission protocol).

    Reads ``telemetry``, ``vehicle``. Writes nothing.

    RUNNING: waiting for an ack. SUCCESS: both accepted. FAILURE: either
    refused or unanswered, the vehicle seen disarmed meanwhile, or ``timeout_s``.
    """

    reads = ("telemetry", "vehicle")
    ports = (Port("timeout_s", float, 10.0, "give up after this long", minimum=0.0),)

    def initialise(self) -> None:
        self._started = self.now
        self._seen_armed = False
        self._step = "mode"
        self._request = self.vehicle.set_mode(self.vehicle.modes.mission)
        self.feedback_message = f"setting {self.vehicle.modes.mission}"

    def update(self) -> Status:
        t = self.telemetry
        # The HEARTBEAT may not show the arming yet; a disarm after it did is fatal.
        self._seen_armed = self._seen_armed or t.armed
        if self._seen_armed and not t.armed:
            self.feedback_message = "vehicle disarmed before the mission started"
            return Status.FAILURE
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"no answer to {self._request.name} after {self.p.timeout_s:g} s"
            return Status.FAILURE
        req = self._request
        if not req.finished:
            return Status.RUNNING
        if not req.accepted:
            what = self.vehicle.modes.mission if self._step == "mode" else "MISSION_START"
            self.feedback_message = f"{what} refused: {result_name(req.result)}"
            return Status.FAILURE
        if self._step == "mode":
            self._step = "start"
            self._request = self.vehicle.start_mission()
            self.feedback_message = "starting the mission"
            return Status.RUNNING
        self.feedback_message = "mission started"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and getattr(self, "_request", None) is not None:
            self._request.cancel()
