"""LinkResync: after a link outage, hold the mission until the autopilot's telemetry is in step again."""

from __future__ import annotations

import logging
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from executive.schema.ports import Port
from executive.tree.blackboard import Emergency

log = logging.getLogger("bt_exec.emergency")


class LinkResync(Leaf):
    """After each link outage, holds what comes after it (the mission branch) until the telemetry is in step.

    Placed last among the emergencies: they have acted already on what came back with the link, and this leaf
    keeps the mission from acting on what is older. It asks for MISSION_CURRENT once and waits for a HEARTBEAT
    after the one that ended the outage (mode, armed) and a MISSION_CURRENT newer than the return, at most
    ``resync_timeout_s``, so that nothing is re-armed or re-uploaded blindly. Outages are counted by the
    telemetry (``link_outages``), so one too short for any tick to see is resynchronised too.

    Reads ``telemetry``. Writes nothing. Acts through the vehicle interface (the MISSION_CURRENT request).

    RUNNING: resynchronising. FAILURE: in step (the mission branch may run). Never SUCCESS.
    """

    # The link-lost branch's second half: its FAILURE is "nothing to hold", as a quiet emergency condition's is
    # (the log and the timeline show no failure); it never fires.
    branch = Emergency.LINK_LOST
    acts = True
    ports = (Port("resync_timeout_s", float, 5.0, "longest wait for fresh telemetry after the link returns",
                  minimum=0.0),)

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._outages_synced = 0
        self._back_at: float | None = None
        self._heartbeats_at_back = 0

    def update(self) -> Status:
        t = self.telemetry
        if not t.link_ok or t.link_outages <= self._outages_synced:
            self.feedback_message = "in step"
            return Status.FAILURE
        if self._back_at is None:
            self._back_at = t.time
            self._heartbeats_at_back = t.heartbeats
            self.vehicle.request_message(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)
            self.feedback_message = "link back: resynchronising"
        fresh = (t.heartbeats > self._heartbeats_at_back and t.mission_current_time is not None
                 and t.mission_current_time > self._back_at)
        if fresh or t.time - self._back_at > self.p.resync_timeout_s:
            log.warning("in step after the link outage: mode %s, %s, mission item %s", t.mode,
                        "armed" if t.armed else "disarmed", t.mission_current_seq)
            self._outages_synced, self._back_at = t.link_outages, None
            self.feedback_message = "in step"
            return Status.FAILURE
        return Status.RUNNING
