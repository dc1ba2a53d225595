"""LinkLost: no autopilot heartbeat."""

from __future__ import annotations

import logging
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Status
from behaviours.emergency import EmergencyCondition
from executive.schema.ports import Port
from executive.tree.blackboard import Emergency

log = logging.getLogger("bt_exec.emergency")


class LinkLost(EmergencyCondition):
    """Holds the tree while the autopilot's heartbeat is missing.

    While the link is lost the autopilot's own failsafe is in charge: nothing
    is commanded and the port stays open. When heartbeats return, the leaf
    asks for MISSION_CURRENT and waits for a fresh HEARTBEAT (mode, armed) and
    MISSION_CURRENT before the tree acts again, so nothing is re-armed or
    re-uploaded blindly. Lost for longer than ``link_lost_exit_s``: the run
    ends (exit 3, emergency ``link_lost``).

    Reads ``telemetry``, ``emergency``. Writes ``emergency``, ``emergency_detail``. Acts through
    the vehicle interface (the MISSION_CURRENT request).

    RUNNING: lost, or resynchronising. SUCCESS: lost past ``link_lost_exit_s``.
    FAILURE: the link is up and in step (the mission branch may run).
    """

    branch = Emergency.LINK_LOST
    acts = True
    ports = (
        Port("link_lost_exit_s", float, 60.0, "end the run when lost this long", minimum=0.0),
        Port("resync_timeout_s", float, 5.0, "longest wait for fresh telemetry after the link returns",
             minimum=0.0),
    )

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._lost_since: float | None = None
        self._back_at: float | None = None
        self._heartbeats_at_back = 0

    def update(self) -> Status:
        if self.fired:
            return Status.SUCCESS
        t = self.telemetry
        if not t.link_ok:
            if self._lost_since is None:
                self._lost_since = t.time
                log.warning("link lost: the autopilot's failsafe is in charge")
            self._back_at = None
            if t.time - self._lost_since > self.p.link_lost_exit_s:
                self.latch(f"no autopilot heartbeat for {self.p.link_lost_exit_s:g} s")
                self.feedback_message = "link lost for good"
                return Status.SUCCESS
            self.feedback_message = "link lost: waiting for the autopilot's heartbeat"
            return Status.RUNNING
        if self._lost_since is None:
            self.feedback_message = "link up"
            return Status.FAILURE
        if self._back_at is None:
            self._back_at = t.time
            self._heartbeats_at_back = t.heartbeats
            self.vehicle.request_message(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)
            self.feedback_message = "link back: resynchronising"
        fresh = (t.heartbeats > self._heartbeats_at_back and t.mission_current_time is not None
                 and t.mission_current_time > self._back_at)
        if fresh or t.time - self._back_at > self.p.resync_timeout_s:
            log.warning("link back after %.1f s: mode %s, %s, mission item %s", t.time - self._lost_since,
                        t.mode, "armed" if t.armed else "disarmed", t.mission_current_seq)
            self._lost_since = self._back_at = None
            self.feedback_message = "link up"
            return Status.FAILURE
        return Status.RUNNING
