"""UploadMission: send the mission with the MAVLink mission protocol, then read it back."""

from __future__ import annotations

import dataclasses
import logging

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from executive.autopilots.storage import compare_readback, storage_for
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TIMEOUT_PORTS, TransferResult, TransferTimeouts
from executive.mission.geodesy import distance_m
from executive.mission.types import UploadReport
from executive.schema.ports import Port, reads, writes
from executive.vehicle.mavlink_vehicle import TransferHandle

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

    RUNNING: transferring. SUCCESS: accepted (and read back identical; an
    upload whose final MISSION_ACK was lost also succeeds if the read-back is
    identical).
    FAILURE: a NACK (the MAV_MISSION_RESULT is in the feedback), retries
    exhausted, or a read-back that differs. ``terminate()`` cancels a transfer
    under way.
    """

    acts = True
    ports = (
        reads("plan", "mission_plan", "the plan to upload"),
        writes("report", "upload", "how the upload went"),
        writes("transfer_progress", "transfer_progress", "(items done, items total)"),
        Port("verify", bool, True, "read the mission back and compare"),
        reads("in_flight", "in_flight_at_start", "already flying: read back and attach, never upload",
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
        self._upload: TransferHandle = self.vehicle.upload_mission(self._items, self._timeouts)
        self.cancel_on_halt = [self._upload]
        self.feedback_message = f"uploading {len(self._items)} items"

    def update(self) -> Status:
        if self.optional("in_flight"):
            return self._attach()
        up = self._upload
        if up.outcome is TransferResult.NOT_IN_CONTROL:
            self.feedback_message = "not in control of the vehicle: no upload"
            return Status.FAILURE
        if not up.finished:
            self.bb.transfer_progress = (up.done_items, up.total)
            return Status.RUNNING
        self.bb.transfer_progress = (up.done_items, up.total)
        # A final MISSION_ACK lost on the way back leaves the mission stored but
        # unacknowledged; only the read-back can tell, so it decides.
        ack_lost = up.outcome is TransferResult.TIMEOUT and up.last_item_requested and self.p.verify
        if not up.ok and not ack_lost:
            self._report(up.outcome, False, up.detail)
            self.feedback_message = f"upload failed: {up.outcome}" + (f" ({up.detail})" if up.detail else "")
            return Status.FAILURE
        if not self.p.verify:
            self._report(TransferResult.ACCEPTED, False)
            self.feedback_message = f"uploaded {up.total} items in {up.seconds or 0.0:.2f} s (not verified)"
            return Status.SUCCESS
        if self._download is None:
            self._download = self.vehicle.download_mission(self._timeouts)
            self.cancel_on_halt = [self._download]
            self.feedback_message = f"verifying {up.total} items"
            return Status.RUNNING
        down = self._download
        if not down.finished:
            return Status.RUNNING
        if not down.ok:
            self._report(up.outcome, False, f"read-back failed: {down.outcome}")
            self.feedback_message = f"read-back failed: {down.outcome}" + \
                ("" if up.ok else " (and the upload was never acknowledged)")
            return Status.FAILURE
        diff = compare_readback(self._items, down.items, storage_for(self.vehicle.autopilot))
        if diff:
            self._report(up.outcome, False, str(diff))
            self.feedback_message = f"read-back differs: {diff}"
            return Status.FAILURE
        if up.ok:
            self._report(TransferResult.ACCEPTED, True)
            self.feedback_message = f"uploaded and verified {up.total} items"
        else:
            self._report(TransferResult.ACCEPTED, True, "final MISSION_ACK never arrived; the read-back is identical")
            self.feedback_message = f"uploaded and verified {up.total} items (final ack lost)"
        return Status.SUCCESS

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
                                storage_for(self.vehicle.autopilot)) if down.ok else None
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

    def _report(self, result: TransferResult | None, verified: bool, detail: str = "") -> None:
        down = self._download
        self.bb.report = UploadReport(result, len(self._items), self._upload.seconds, verified,
                                      down.seconds if down is not None else None, detail)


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
