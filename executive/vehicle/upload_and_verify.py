"""Upload a mission and read it back: the one policy that UploadMission and ``bt-exec upload`` share."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

from executive.autopilots.capacity import capacity_note
from executive.autopilots.storage import compare_readback
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import DEFAULT_TIMEOUTS, TransferResult, TransferTimeouts
from executive.mission.progress import UploadReport
from executive.schema.clock import monotonic
from executive.vehicle.interface import MISSION, TransferHandle, VehicleInterface

log = logging.getLogger("bt_exec.mission")

# MAV_MISSION_RESULTs a moment may change: ERROR (ArduPilot's answer to a transfer it cannot take now), DENIED
# (ArduPilot: another ground station's upload is under way, one uploader at a time), OPERATION_CANCELLED (the
# autopilot ended the transfer). Each is answered with a fresh transfer (a new MISSION_COUNT), as MAVSDK's
# MissionTransferClient retries, REFUSAL_WAIT_S later, at most REFUSAL_RETRIES times.
TRANSIENT = frozenset({TransferResult.ERROR, TransferResult.DENIED, TransferResult.OPERATION_CANCELLED})
REFUSAL_RETRIES = 2
REFUSAL_WAIT_S = 1.0
# A read-back that timed out (PX4 SITL under load: 10 of 12 items in 2.6 s, every item's retries spent) says
# nothing of the mission on board: it is read once more, at once, before the upload fails. A read-back that
# differs is never read again: the autopilot answered, and its answer is not this mission.
READBACK_RETRIES = 1
# What cannot change by asking again with the same mission: said as such, never retried.
INVALID_ITEM = frozenset({TransferResult.UNSUPPORTED_FRAME, TransferResult.UNSUPPORTED, TransferResult.INVALID,
                          TransferResult.INVALID_PARAM1, TransferResult.INVALID_PARAM2, TransferResult.INVALID_PARAM3,
                          TransferResult.INVALID_PARAM4, TransferResult.INVALID_PARAM5_X,
                          TransferResult.INVALID_PARAM6_Y, TransferResult.INVALID_PARAM7})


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

    A transient refusal (:data:`TRANSIENT`) is answered with a fresh upload ``refusal_wait_s`` later on
    ``clock`` (the flight's own: the stepped one in a campaign), at most ``refusal_retries`` times, and said
    (the log, ``note``, the outcome's message, the report's ``refusals``). NO_SPACE, an unsupported or invalid
    item are never sent again: the same mission would be refused again, and the message says why. A read-back
    that times out is read again at once, :data:`READBACK_RETRIES` times, before the upload fails.

    ``poll()`` is None while a transfer runs, then the :class:`UploadOutcome` (the same on every later call);
    ``transfer`` is the one under way, for progress; ``note`` says what it is doing; ``cancel()`` stops it.
    """

    def __init__(self, vehicle: VehicleInterface, items: list[MissionItem],
                 timeouts: TransferTimeouts = DEFAULT_TIMEOUTS, verify: bool = True,
                 mission_type: int = MISSION, refusal_retries: int = REFUSAL_RETRIES,
                 refusal_wait_s: float = REFUSAL_WAIT_S, clock: Callable[[], float] = monotonic) -> None:
        self._vehicle = vehicle
        self.refusal_retries = refusal_retries
        self.refusal_wait_s = refusal_wait_s
        self._clock = clock
        self.refusals: tuple[TransferResult, ...] = ()  # answered by a fresh upload
        self._again_at: float | None = None  # a fresh upload is due then
        self._cancelled = False
        self.note = ""
        self.items = list(items)
        self.timeouts = timeouts
        self.verify = verify
        self.mission_type = mission_type
        self.capacity_note = capacity_note(len(self.items), vehicle.flavour) if mission_type == MISSION else None
        if self.capacity_note:  # said before MISSION_COUNT goes: the autopilot's NO_SPACE is then no surprise
            log.warning("%s", self.capacity_note)
        self.upload: TransferHandle = vehicle.upload_mission(self.items, timeouts, mission_type)
        self.download: TransferHandle | None = None
        self.readbacks_lost: tuple[TransferResult, ...] = ()  # read-backs that ended unanswered, read again
        self._outcome: UploadOutcome | None = None

    @property
    def transfer(self) -> TransferHandle:
        return self.download if self.download is not None else self.upload

    def cancel(self) -> None:
        self._cancelled = True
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
        if up.outcome in TRANSIENT and len(self.refusals) < self.refusal_retries and not self._cancelled:
            self._again(up.outcome)
            return None
        ack_lost = up.outcome is TransferResult.TIMEOUT and up.last_item_requested and self.verify
        if not up.ok and not ack_lost:
            return self._end(False, up.outcome, False, f"upload failed: {up.outcome}"
                             + (f" ({up.detail})" if up.detail else "") + self._why_final(up.outcome), up.detail)
        if not self.verify:
            return self._end(True, TransferResult.ACCEPTED, False,
                             f"uploaded {up.total} items in {up.seconds or 0.0:.2f} s (not verified)")
        if self.download is None:
            self.download = self._vehicle.download_mission(self.timeouts, self.mission_type)
            return None
        down = self.download
        if not down.finished:
            return None
        if down.outcome in (TransferResult.TIMEOUT, *TRANSIENT) and len(self.readbacks_lost) < READBACK_RETRIES \
                and not self._cancelled:
            self.readbacks_lost += (down.outcome,)
            self.note = f"read-back {down.outcome}: reading the mission back again"
            log.warning("mission %s", self.note)
            self.download = self._vehicle.download_mission(self.timeouts, self.mission_type)
            return None
        if not down.ok:
            why = f"read-back failed: {down.outcome}" + (
                f" (read {len(self.readbacks_lost) + 1} times)" if self.readbacks_lost else "")
            return self._end(False, up.outcome, False,
                             why + ("" if up.ok else " (and the upload was never acknowledged)"), why,
                             verify_error=f"read-back {down.outcome}")
        diff = compare_readback(self.items, down.items, self._vehicle.flavour.storage)
        if diff:
            return self._end(False, up.outcome, False, f"read-back differs: {diff}", str(diff), verify_error=str(diff))
        if up.ok:
            return self._end(True, TransferResult.ACCEPTED, True, f"uploaded and verified {up.total} items")
        return self._end(True, TransferResult.ACCEPTED, True,
                         f"uploaded and verified {up.total} items (final ack lost)",
                         "final MISSION_ACK never arrived; the read-back is identical")

    def _again(self, refused: TransferResult) -> None:
        """A transient refusal: a fresh upload once ``refusal_wait_s`` has passed on the flight's clock."""
        now = self._clock()
        if self._again_at is None:
            self._again_at = now + self.refusal_wait_s
            self.note = (f"upload refused ({refused}): sending it again in {self.refusal_wait_s:g} s "
                         f"({len(self.refusals) + 1} of {self.refusal_retries})")
            log.warning("mission %s", self.note)
        elif now >= self._again_at:
            self._again_at = None
            self.refusals += (refused,)
            self.note = f"uploading {len(self.items)} items again (refused: {', '.join(map(str, self.refusals))})"
            self.upload = self._vehicle.upload_mission(self.items, self.timeouts, self.mission_type)

    def _why_final(self, result: TransferResult | None) -> str:
        """Why a refusal ends it: retries spent, or a refusal that no retry can change."""
        if result in TRANSIENT:
            if self._cancelled:
                return "; stopped before sending it again"
            return f"; refused {len(self.refusals) + 1} times ({self._refused_text(result)}), not sent again"
        if result is TransferResult.NO_SPACE:
            return (f"; the autopilot has no room for {len(self.items)} items: not sent again (the same count "
                    "is refused again)")
        if result in INVALID_ITEM:
            return "; the autopilot refuses the items as they are: not sent again (fix the item)"
        return ""

    def _refused_text(self, last: TransferResult) -> str:
        return ", ".join(str(r) for r in (*self.refusals, last))

    def _end(self, ok: bool, result: TransferResult | None, verified: bool, message: str, detail: str = "",
             verify_error: str | None = None) -> UploadOutcome:
        down = self.download
        if ok and self.readbacks_lost:
            lost = ", ".join(map(str, self.readbacks_lost))
            message += f" (read back {len(self.readbacks_lost) + 1} times: {lost} first)"
        if ok and self.refusals:
            said = ", ".join(map(str, self.refusals))
            message += f" (after {len(self.refusals)} refusal{'s' if len(self.refusals) > 1 else ''}: {said}; " \
                       f"sent again {self.refusal_wait_s:g} s later)"
        report = UploadReport(result, len(self.items), self.upload.seconds, verified,
                              down.seconds if down is not None else None, detail, self.upload.done_items,
                              self.refusals)
        return UploadOutcome(ok, report, message, verify_error)
