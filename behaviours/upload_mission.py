"""UploadMission: send the mission with the MAVLink mission protocol, then read it back."""

from __future__ import annotations

import dataclasses
import logging

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from executive.autopilots.storage import compare_readback
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TIMEOUT_PORTS, TransferResult, TransferTimeouts
from executive.mission.geodesy import distance_m
from executive.mission.progress import UploadReport
from executive.mission.types import MissionPlan
from executive.schema.ports import Output, Port, reads, writes
from executive.vehicle.interface import TransferHandle
from executive.vehicle.upload_and_verify import UploadAndVerify

log = logging.getLogger("bt_exec.behaviours")


class UploadMission(Leaf):
    """Uploads the plan (``mission_plan``) and, with ``verify``, downloads it again to compare.

    The transfer itself runs in the link's reader thread (every
    MISSION_REQUEST_INT is answered as it arrives); this leaf starts it and
    watches it. Read-back is on by default because lossy links have been seen
    to "succeed" with a partial mission. It compares what the autopilot can
    hold of each item (``executive.autopilots.storage``: ArduPilot keeps whole
    seconds, centimetres and frame 0 for commands without a position; its home
    at seq 0 is not compared).

    In the air already (``in_flight_at_start``: bt-exec restarted during a
    flight) nothing is uploaded: the mission on board is read back and
    compared with the plan. The same: SUCCESS, the run attaches to the flight.
    Not the same, or unreadable: the executive gives up control
    (``relinquish``: it commands nothing more, whatever happens) and watches
    until the vehicle is down and disarmed, then FAILURE saying why.

    Reads ``telemetry``, ``mission_plan``, ``in_flight_at_start`` (optional). Writes ``upload``
    (UploadReport) and ``transfer_progress`` ((done, total)). Acts through the vehicle interface.

    RUNNING: transferring, or waiting to upload again after a transient refusal (ERROR, DENIED,
    OPERATION_CANCELLED: a fresh upload 1 s later on the flight's clock, at most twice; the policy of
    :mod:`executive.vehicle.upload_and_verify`). SUCCESS: accepted (and read back identical; an
    upload whose final MISSION_ACK was lost also succeeds if the read-back is
    identical).
    FAILURE: a NACK that cannot change (NO_SPACE, an unsupported or invalid item) or a transient one
    three times (the MAV_MISSION_RESULT is in the feedback), retries exhausted, or a read-back that
    differs. ``terminate()`` cancels a transfer under way.
    """

    acts = True
    ports = (
        reads("plan", "mission_plan", of=MissionPlan, doc="the plan to upload"),
        writes("report", "upload", of=UploadReport, role=Output.UPLOAD, doc="how the upload went"),
        writes("transfer_progress", "transfer_progress", of=tuple[int, int], role=Output.TRANSFER_PROGRESS,
               doc="(items done, items total)"),
        Port("verify", bool, True, "read the mission back and compare"),
        reads("in_flight", "in_flight_at_start", of=bool, doc="already flying: read back and attach, never upload",
              optional=True),
        *TIMEOUT_PORTS,
    )

    def initialise(self) -> None:
        self._timeouts = TransferTimeouts(self.p.timeout_s, self.p.item_timeout_s, self.p.retries)
        self._items = list(self.bb.plan.items)
        self._watching: str | None = None
        self._download: TransferHandle | None = None
        if self.optional("in_flight"):
            self._download = self.vehicle.download_mission(self._timeouts)
            self.cancel_on_halt = [self._download]
            self.feedback_message = "in flight already: reading the mission on board"
            return
        self._policy = UploadAndVerify(self.vehicle, self._items, self._timeouts, self.p.verify)
        self.cancel_on_halt = [self._policy]
        self.feedback_message = f"uploading {len(self._items)} items"

    def update(self) -> Status:
        if self.optional("in_flight"):
            return self._attach()
        outcome = self._policy.poll()
        up = self._policy.upload
        self.bb.transfer_progress = (up.done_items, up.total)
        if outcome is None:
            if self._policy.download is not None:
                self.feedback_message = f"verifying {up.total} items"
            elif self._policy.note:  # a transient refusal, and the fresh upload that answers it
                self.feedback_message = self._policy.note
            return Status.RUNNING
        if outcome.report is not None:
            self.bb.report = outcome.report
        self.feedback_message = outcome.message
        return Status.SUCCESS if outcome.ok else Status.FAILURE

    def _attach(self) -> Status:
        """In the air at the start: the mission on board is this one (attach), or the executive only watches."""
        if self._watching is not None:
            t = self.telemetry
            if t.on_ground and not t.armed:
                self.feedback_message = f"watched to the ground, commanding nothing: {self._watching}"
                return Status.FAILURE
            return Status.RUNNING
        down = self._download
        assert down is not None
        if not down.finished:
            return Status.RUNNING
        diff = compare_readback(_takeoff_as_flown(self._items, down.items), down.items,
                                self.vehicle.flavour.storage) if down.ok else None
        if down.ok and diff is None:
            self.bb.report = UploadReport(TransferResult.ACCEPTED, len(self._items), None, True, down.seconds,
                                          "attached in flight: the mission on board is this one")
            self.feedback_message = f"attached in flight: the {len(self._items)} items on board are this mission's"
            return Status.SUCCESS
        why = (f"the mission on board is not this one ({diff})" if down.ok
               else f"the mission on board could not be read ({down.outcome})")
        self._watching = f"in flight at the start and {why}"
        self.bb.report = UploadReport(None, len(self._items), None, False, down.seconds, self._watching)
        self.vehicle.relinquish(self._watching)
        self.feedback_message = f"watching only: {why}"
        return Status.RUNNING



TAKEOFF_MATCH_M = 5.0


def _takeoff_as_flown(planned: list[MissionItem], stored: list[MissionItem]) -> list[MissionItem]:
    """The plan with its take-off where the stored one is, if that is within ``TAKEOFF_MATCH_M``.

    A built take-off is where the vehicle stood when it was built; built again in the air it is the home
    instead, which GPS drift puts a little apart."""
    out = list(planned)
    for seq, item in enumerate(planned):
        if item.command == mavlink.MAV_CMD_NAV_TAKEOFF and seq < len(stored) \
                and stored[seq].command == item.command and (item.x or item.y):
            if distance_m(item.lat_deg, item.lon_deg, stored[seq].lat_deg, stored[seq].lon_deg) <= TAKEOFF_MATCH_M:
                out[seq] = dataclasses.replace(item, x=stored[seq].x, y=stored[seq].y)
            break
    return out
