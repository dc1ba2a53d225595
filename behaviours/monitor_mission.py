"""MonitorMission: follow the mission's progress until its final item."""

from __future__ import annotations

import logging

from executive.blackboard import Progress
from executive.ports import Port

from behaviours.base import Leaf, Status

log = logging.getLogger("bt_exec.behaviours")


class MonitorMission(Leaf):
    """Follows MISSION_CURRENT and MISSION_ITEM_REACHED while the mission flies.

    Reads ``telemetry``, ``mission_plan``. Writes ``progress`` (PoIs reached /
    total, current seq).

    RUNNING: the mission is under way. SUCCESS: the final item (RTL or LAND)
    is current. FAILURE: the vehicle, once seen armed, disarmed before the final item, or
    ``timeout_s`` (0: none) passed.
    """

    reads = ("telemetry", "mission_plan")
    writes = ("progress",)
    ports = (Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),)

    def initialise(self) -> None:
        self._started = self.now
        self._last = None
        self._seen_armed = False
        self.feedback_message = "mission under way"

    def update(self) -> Status:
        t = self.telemetry
        plan = self.bb.mission_plan
        current = t.mission_current_seq
        reached = plan.pois_reached(t.mission_reached, current)
        progress = Progress(reached, len(plan.poi_seqs), current)
        if progress != self._last:
            if self._last is None or reached != self._last.pois_reached:
                log.info("%d/%d PoIs reached", reached, progress.pois_total)
                self.feedback_message = f"{reached}/{progress.pois_total} PoIs reached"
            self.bb.progress = progress
            self._last = progress
        if current is not None and current >= plan.end_seq:
            self.feedback_message = f"final item under way, {reached}/{len(plan.poi_seqs)} PoIs reached"
            return Status.SUCCESS
        self._seen_armed = self._seen_armed or t.armed
        if self._seen_armed and not t.armed:
            self.feedback_message = f"vehicle disarmed at item {current}, before the end of the mission"
            return Status.FAILURE
        if self.p.timeout_s and t.time - self._started > self.p.timeout_s:
            self.feedback_message = f"mission not finished after {self.p.timeout_s:g} s"
            return Status.FAILURE
        return Status.RUNNING
