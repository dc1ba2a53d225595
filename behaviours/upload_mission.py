"""UploadMission: send the mission with the MAVLink mission protocol, then read it back."""

from __future__ import annotations

import logging

from behaviours.base import Leaf, Status
from executive.blackboard import UploadReport
from executive.mission_storage import compare_readback, storage_for
from executive.mission_transfer import TIMEOUT_PORTS, TransferResult, TransferTimeouts
from executive.ports import Port, reads, writes
from executive.vehicle import TransferHandle, VehicleInterface

log = logging.getLogger("bt_exec.behaviours")


class UploadMission(Leaf):
    """Uploads the plan (``mission_plan``) and, with ``verify``, downloads it again to compare.

    The transfer itself runs in the link's reader thread (every
    MISSION_REQUEST_INT is answered as it arrives); this leaf starts it and
    watches it. Read-back is on by default because lossy links have been seen
    to "succeed" with a partial mission. It compares what the autopilot can
    hold of each item (``executive.mission_storage``: ArduPilot keeps whole
    seconds, centimetres and frame 0 for commands without a position; its home
    at seq 0 is not compared).

    Reads ``telemetry``, ``mission_plan``. Writes ``upload`` (UploadReport) and
    ``transfer_progress`` ((done, total)). Acts through the vehicle interface.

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
        *TIMEOUT_PORTS,
    )

    def initialise(self) -> None:
        self._timeouts = TransferTimeouts(self.p.timeout_s, self.p.item_timeout_s, self.p.retries)
        self._items = list(self.bb.plan.items)
        self._upload: TransferHandle = self.vehicle.upload_mission(self._items, self._timeouts)
        self._download: TransferHandle | None = None
        self.cancel_on_halt = [_CancelTransfer(self.vehicle, self._upload)]
        self.feedback_message = f"uploading {len(self._items)} items"

    def update(self) -> Status:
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
            self.cancel_on_halt = [_CancelTransfer(self.vehicle, self._download)]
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
        diff = compare_readback(self._items, down.items, storage_for(self.vehicle.flavour))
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

    def _report(self, result: TransferResult | None, verified: bool, detail: str = "") -> None:
        down = self._download
        self.bb.report = UploadReport(result, len(self._items), self._upload.seconds, verified,
                                      down.seconds if down is not None else None, detail)


class _CancelTransfer:
    """A transfer under way, cancelled through the vehicle interface if the leaf is halted."""

    def __init__(self, vehicle: VehicleInterface, transfer: TransferHandle) -> None:
        self._vehicle, self._transfer = vehicle, transfer

    def cancel(self) -> None:
        if not self._transfer.finished:
            log.info("mission %s cancelled", self._transfer.kind)
            self._vehicle.cancel_transfer(self._transfer)
