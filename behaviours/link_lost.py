"""LinkLost: no autopilot heartbeat."""

from __future__ import annotations

import logging
from typing import Any

from behaviours.base import Status
from behaviours.emergency import EmergencyCondition
from executive.schema.ports import Port
from executive.tree.blackboard import Emergency

log = logging.getLogger("bt_exec.emergency")


class LinkLost(EmergencyCondition):
    """Holds the tree while the autopilot's heartbeat is missing.

    While the link is lost the autopilot's own failsafe is in charge: nothing
    is commanded and the port stays open. When heartbeats return the other
    emergencies are checked at once on what came back (a charge that fell below
    critical meanwhile lands without waiting); ``LinkResync``, last among them,
    then holds the mission branch until it is in step again. Lost for longer
    than ``link_lost_exit_s``: the run ends (exit 3, emergency ``link_lost``).

    Reads ``telemetry``, ``emergency``. Writes ``emergency``, ``emergency_detail``.

    RUNNING: lost. SUCCESS: lost past ``link_lost_exit_s``. FAILURE: the link is up.
    """

    branch = Emergency.LINK_LOST
    ports = (Port("link_lost_exit_s", float, 60.0, "end the run when lost this long", minimum=0.0),)

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._lost_since: float | None = None

    def update(self) -> Status:
        if self.fired:
            return Status.SUCCESS
        t = self.telemetry
        if not t.link_ok:
            if self._lost_since is None:
                self._lost_since = t.time
                log.warning("link lost: the autopilot's failsafe is in charge")
            if t.time - self._lost_since > self.p.link_lost_exit_s:
                self.latch(f"no autopilot heartbeat for {self.p.link_lost_exit_s:g} s")
                self.feedback_message = "link lost for good"
                return Status.SUCCESS
            self.feedback_message = "link lost: waiting for the autopilot's heartbeat"
            return Status.RUNNING
        if self._lost_since is not None:
            log.warning("link back after %.1f s: mode %s, %s", t.time - self._lost_since, t.mode,
                        "armed" if t.armed else "disarmed")
            self._lost_since = None
        self.feedback_message = "link up"
        return Status.FAILURE
