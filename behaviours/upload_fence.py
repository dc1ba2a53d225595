"""UploadFence: the mission's geofence and rally points to the autopilot (mission_type FENCE, then RALLY)."""

from __future__ import annotations

import logging

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from executive.autopilots.storage import compare_readback
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TIMEOUT_PORTS, TransferResult, TransferTimeouts
from executive.mission.fence import AutopilotFence
from executive.schema.ports import Output, reads, writes
from executive.tree.blackboard import MissionContext
from executive.vehicle.interface import TransferHandle
from executive.vehicle.upload_and_verify import UploadAndVerify

log = logging.getLogger("bt_exec.behaviours")

FENCE, RALLY = mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY
NAMES = {FENCE: "fence", RALLY: "rally points"}


class UploadFence(Leaf):
    """Puts the mission's one fence (its polygons and circles) and its rally points on the autopilot, so that
    the autopilot enforces them itself when the executive is gone.

    Each list is read from the autopilot first: one that holds this list already is left alone (a restart in
    the air uploads nothing); else it is uploaded and read back, compared with what this autopilot keeps of
    each item (executive.autopilots.storage). An empty list clears the autopilot's. With the mission's
    autopilot_fence off nothing is sent. An autopilot that answers MAV_MISSION_UNSUPPORTED has no fence
    of its own: with enable the executive's guard flies alone (a warning), with upload it is a FAILURE.

    Reads ``telemetry``, ``mission`` (its geofence and autopilot_fence). Writes ``fence_upload`` (what was done
    with each list). Acts through the vehicle interface.

    A list whose read-back cannot show what the autopilot keeps is uploaded every time: PX4 reads a rally point
    back in frame 6 whether it keeps it in frame 3 (its RTL lands there) or 6 (its RTL flies off).

    RUNNING: reading or uploading. SUCCESS: both lists are on board (or ``off``). FAILURE: a NACK (the item and
    the autopilot's MAV_MISSION_RESULT are in the feedback), retries exhausted, or a read-back that differs.
    """

    acts = True
    ports = (
        reads("mission", "mission", of=MissionContext, doc="the mission, whose fence and rally points go up"),
        writes("report", "fence_upload", of=dict[str, str], role=Output.FENCE_UPLOAD,
               doc="per list (fence, rally points): what was done"),
        *TIMEOUT_PORTS,
    )

    def initialise(self) -> None:
        context = self.bb.mission
        self._mode = context.autopilot_fence
        self._timeouts = TransferTimeouts(self.p.timeout_s, self.p.item_timeout_s, self.p.retries)
        fence = context.geofence
        self._lists: list[tuple[int, list[MissionItem]]] = [(FENCE, fence.fence_items()), (RALLY, fence.rally_items())]
        self._done: dict[str, str] = {}
        self._read: TransferHandle | None = None
        self._policy: UploadAndVerify | None = None
        if self._mode is AutopilotFence.OFF:
            self.feedback_message = "autopilot_fence off: the autopilot's fence is left as it is"
            return
        self._next_list()

    def _next_list(self) -> None:
        mission_type, _ = self._lists[0]
        self._policy = None
        self._read = self.vehicle.download_mission(self._timeouts, mission_type)
        self.cancel_on_halt = [self._read]
        self.feedback_message = f"reading the autopilot's {NAMES[mission_type]}"

    def update(self) -> Status:
        if self._mode is AutopilotFence.OFF:
            return Status.SUCCESS
        mission_type, items = self._lists[0]
        name = NAMES[mission_type]
        if self._policy is None:
            read = self._read
            assert read is not None
            if not read.finished:
                return Status.RUNNING
            if read.outcome is TransferResult.UNSUPPORTED:
                return self._unsupported(name)
            storage = self.vehicle.flavour.storage
            if read.ok and compare_readback(items, read.items, storage) is None \
                    and not (items and storage.frame_unseen(mission_type)):
                self._done[name] = f"{len(items)} on board already"
                return self._list_done()
            self._policy = UploadAndVerify(self.vehicle, items, self._timeouts, True, mission_type)
            self.cancel_on_halt = [self._policy]
            self.feedback_message = f"uploading {len(items)} {name} items"
            return Status.RUNNING
        outcome = self._policy.poll()
        if outcome is None:
            return Status.RUNNING
        if not outcome.ok:
            if self._policy.upload.outcome is TransferResult.UNSUPPORTED:
                return self._unsupported(name)
            self.feedback_message = f"{name}: {outcome.message}"
            return Status.FAILURE
        self._done[name] = f"{len(items)} uploaded and verified" if items else "cleared"
        return self._list_done()

    def _list_done(self) -> Status:
        self._lists.pop(0)
        self.bb.report = dict(self._done)
        if self._lists:
            self._next_list()
            return Status.RUNNING
        self.feedback_message = "on board: " + ", ".join(f"{k} {v}" for k, v in self._done.items())
        return Status.SUCCESS

    def _unsupported(self, name: str) -> Status:
        why = f"the autopilot takes no {name} (MAV_MISSION_UNSUPPORTED)"
        if self._mode is AutopilotFence.UPLOAD:
            self.feedback_message = f"{why}: autopilot_fence upload refuses to fly"
            return Status.FAILURE
        log.warning("%s: the executive's own geofence guard flies alone", why)
        self._done[name] = "not supported by the autopilot"
        return self._list_done()
