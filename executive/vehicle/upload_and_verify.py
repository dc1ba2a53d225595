"""Upload a mission and read it back: the one policy that UploadMission and ``bt-exec upload`` share."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from executive.autopilots.capacity import capacity_note
from executive.autopilots.storage import compare_readback, storage_for
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import DEFAULT_TIMEOUTS, TransferResult, TransferTimeouts
from executive.mission.types import UploadReport
from executive.vehicle.mavlink_vehicle import MISSION, TransferHandle, VehicleInterface

log = logging.getLogger("bt_exec.mission")


@dataclass(frozen=True)
class UploadOutcome:
    ok: bool  # accepted, and read back identical where asked to verify
    report: UploadReport | None  # None: nothing was sent (not in control)
    message: str  # what happened, for a person: the leaf's feedback, the command's line
    verify_error: str | None = None  # why the read-back does not stand for the upload: a difference, or its failure


class UploadAndVerify:
    """The mission protocol's upload through the vehicle interface, then, with ``verify``, a download compared
    item by item with what this autopilot keeps of each command (:mod:`executive.autopilots.storage`).

    A final MISSION_ACK lost on the way back leaves the mission stored but unacknowledged; only the read-back
    can tell, so with ``verify`` it decides (an upload whose last item was asked for and then timed out is
    read back, and is accepted if the mission on board is this one). Read-back is on by default because lossy
    links have been seen to "succeed" with a partial mission.

    ``poll()`` is None while a transfer runs, then the :class:`UploadOutcome` (the same on every later call);
    ``transfer`` is the one under way, for progress; ``cancel()`` stops it.
    """

    def __init__(self, vehicle: VehicleInterface, items: list[MissionItem],
                 timeouts: TransferTimeouts = DEFAULT_TIMEOUTS, verify: bool = True,
                 mission_type: int = MISSION) -> None:
        self._vehicle = vehicle
        self.items = list(items)
        self.timeouts = timeouts
        self.verify = verify
        self.mission_type = mission_type
        self.capacity_note = capacity_note(len(self.items), vehicle.autopilot) if mission_type == MISSION else None
        if self.capacity_note:  # said before MISSION_COUNT goes: the autopilot's NO_SPACE is then no surprise
            log.warning("%s", self.capacity_note)
        self.upload: TransferHandle = vehicle.upload_mission(self.items, timeouts, mission_type)
        self.download: TransferHandle | None = None
        self._outcome: UploadOutcome | None = None

    @property
    def transfer(self) -> TransferHandle:
        return self.download if self.download is not None else self.upload

    def cancel(self) -> None:
        self.transfer.cancel()

    def poll(self) -> UploadOutcome | None:
        if self._outcome is None:
            self._outcome = self._step()
        return self._outcome

    def _step(self) -> UploadOutcome | None:
        up = self.upload
        if up.outcome is TransferResult.NOT_IN_CONTROL:
            return UploadOutcome(False, None, "not in control of the vehicle: no upload")
        if not up.finished:
            return None
        ack_lost = up.outcome is TransferResult.TIMEOUT and up.last_item_requested and self.verify
        if not up.ok and not ack_lost:
            return self._end(False, up.outcome, False,
                             f"upload failed: {up.outcome}" + (f" ({up.detail})" if up.detail else ""), up.detail)
        if not self.verify:
            return self._end(True, TransferResult.ACCEPTED, False,
                             f"uploaded {up.total} items in {up.seconds or 0.0:.2f} s (not verified)")
        if self.download is None:
            self.download = self._vehicle.download_mission(self.timeouts, self.mission_type)
            return None
        down = self.download
        if not down.finished:
            return None
        if not down.ok:
            why = f"read-back failed: {down.outcome}"
            return self._end(False, up.outcome, False,
                             why + ("" if up.ok else " (and the upload was never acknowledged)"), why,
                             verify_error=f"read-back {down.outcome}")
        diff = compare_readback(self.items, down.items, storage_for(self._vehicle.autopilot))
        if diff:
            return self._end(False, up.outcome, False, f"read-back differs: {diff}", str(diff), verify_error=str(diff))
        if up.ok:
            return self._end(True, TransferResult.ACCEPTED, True, f"uploaded and verified {up.total} items")
        return self._end(True, TransferResult.ACCEPTED, True,
                         f"uploaded and verified {up.total} items (final ack lost)",
                         "final MISSION_ACK never arrived; the read-back is identical")

    def _end(self, ok: bool, result: TransferResult | None, verified: bool, message: str, detail: str = "",
             verify_error: str | None = None) -> UploadOutcome:
        down = self.download
        report = UploadReport(result, len(self.items), self.upload.seconds, verified,
                              down.seconds if down is not None else None, detail, self.upload.done_items)
        return UploadOutcome(ok, report, message, verify_error)
