"""MissionSwap: a new mission uploaded in place of the one on board, the old one put back if the new one fails.

ChangeMission (in flight) and ChangeOnGround (before take-off) each keep one while a change goes up; they differ
only in what they make of its end (:class:`Swapped`).
"""

from __future__ import annotations

import enum
from collections.abc import Sequence
from dataclasses import dataclass

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferTimeouts
from executive.vehicle.interface import VehicleInterface
from executive.vehicle.upload_and_verify import UploadAndVerify


class Swapped(enum.Enum):
    NEW = "new"  # the new mission is on board (accepted, and read back identical where asked to verify)
    OLD = "old"  # the new one did not go up (or was given up): the old one is on board again
    NEITHER = "neither"  # the old one could not be put back either: what is on board is not known


@dataclass(frozen=True)
class SwapResult:
    swapped: Swapped
    why: str = ""  # OLD, NEITHER: why the new mission is not the one on board
    restore_error: str = ""  # NEITHER: what the upload putting the old one back said


class MissionSwap:
    """Uploads ``new`` through the vehicle interface with UploadMission's policy (:class:`UploadAndVerify`: read
    back with ``verify``, transient refusals sent again); if it fails, uploads ``old`` again the same way.

    :meth:`put_back` starts at the second step, for a new mission that went up and was then given up (the vehicle
    was never sent on to it). ``poll()`` is None while a transfer runs, then the :class:`SwapResult` (the same on
    every later call); ``note`` says what it is doing; ``cancel()`` stops the transfer under way.
    """

    def __init__(self, vehicle: VehicleInterface, old: Sequence[MissionItem], new: Sequence[MissionItem] | None,
                 timeouts: TransferTimeouts, verify: bool = True, why: str = "") -> None:
        self._vehicle, self._old, self._timeouts, self._verify = vehicle, list(old), timeouts, verify
        self._result: SwapResult | None = None
        self.why = why
        self.restoring = new is None
        self._upload = self._start(self._old if new is None else list(new))

    @classmethod
    def put_back(cls, vehicle: VehicleInterface, old: Sequence[MissionItem], why: str, timeouts: TransferTimeouts,
                 verify: bool = True) -> MissionSwap:
        """Only the old mission uploaded again: ``why`` the new one on board is given up."""
        return cls(vehicle, old, None, timeouts, verify, why)

    @property
    def note(self) -> str:
        return "restoring the mission" if self.restoring else f"uploading {len(self._upload.items)} items"

    @property
    def new_on_board(self) -> bool:
        """The new mission went up (accepted, or its final ack lost) and is read back: what the autopilot says of
        its mission now (MISSION_CURRENT, MISSION_ITEM_REACHED) is of the new one."""
        return not self.restoring and self._upload.download is not None

    def cancel(self) -> None:
        self._upload.cancel()

    def poll(self) -> SwapResult | None:
        if self._result is not None:
            return self._result
        outcome = self._upload.poll()
        if outcome is None:
            return None
        if not self.restoring:
            if outcome.ok:
                self._result = SwapResult(Swapped.NEW)
                return self._result
            self.why, self.restoring = f"the new mission did not go up: {outcome.message}", True
            self._upload = self._start(self._old)
            return None
        self._result = SwapResult(Swapped.OLD, self.why) if outcome.ok else \
            SwapResult(Swapped.NEITHER, self.why, outcome.message)
        return self._result

    def _start(self, items: list[MissionItem]) -> UploadAndVerify:
        return UploadAndVerify(self._vehicle, items, self._timeouts, self._verify)
