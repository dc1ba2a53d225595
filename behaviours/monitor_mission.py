"""MonitorMission: follow the mission's progress until its final item."""

from __future__ import annotations

import logging
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from executive.mission.changes import MissionChanges
from executive.mission.progress import Progress
from executive.mission.types import MissionPlan
from executive.schema.counts import noun_for
from executive.schema.ports import Output, Port, reads, updates

log = logging.getLogger("bt_exec.behaviours")


class MonitorMission(Leaf):
    """Follows MISSION_CURRENT and MISSION_ITEM_REACHED while the mission flies.

    Progress is rebuilt from what the autopilot reports: a PoI counts as
    reached when its MISSION_ITEM_REACHED arrives or when MISSION_CURRENT has
    gone beyond it. After a link outage the ITEM_REACHED messages sent during
    it are gone; those PoIs are still counted, and listed as unconfirmed. The
    highest seq seen survives this leaf being interrupted (a link outage
    halts the tree) because it lives in ``progress``.

    Reads ``telemetry``, ``mission_plan``, ``progress``, and ``mission_changes`` and ``mission_swapping`` where
    ChangeMission wrote them (while a new mission is on board and the plan not yet swapped, progress waits).
    Writes ``progress`` (PoIs reached / total of the plan flying, highest seq, PoIs passed unseen). What it says
    (the console's "N/M PoIs reached", its feedback) counts the flight's PoIs as the summary does: after a change
    in flight, those reached under earlier plans and those added too.

    RUNNING: the mission is under way. SUCCESS: the final item (RTL or LAND)
    is current; for a plan whose final item does not land (a mission file
    flown as it is), once that item is reached (MISSION_ITEM_REACHED, or
    MISSION_CURRENT's mission_state COMPLETE), so that its PoI counts.
    FAILURE: the vehicle, once seen armed (in this run: also before a link outage halted this leaf), disarmed
    before the final item, or ``timeout_s`` (0: none) passed.
    """

    ports = (
        reads("plan", "mission_plan", of=MissionPlan, doc="the mission flying"),
        updates("progress", "progress", of=Progress, role=Output.PROGRESS,
                doc="PoIs reached, kept across interruptions"),
        reads("changes", "mission_changes", of=MissionChanges, optional=True,
              doc="the mission's changes in flight (ChangeMission): the flight's PoIs, for what it says"),
        reads("swapping", "mission_swapping", of=bool, optional=True,
              doc="ChangeMission's new mission on board, the plan not yet swapped: progress waits"),
        Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),
    )

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        # Kept across interruptions: back from a link outage during which the vehicle came down and disarmed (the
        # autopilot's failsafe landed it, or it rebooted in the air), the first heartbeat shows it disarmed.
        self._seen_armed = False

    def initialise(self) -> None:
        self._started = self.now
        previous = self.optional("progress")
        self._last: Progress | None = previous
        self._highest = previous.current_seq if previous is not None else None
        self._plan: MissionPlan | None = None
        self._asked: tuple[Any, ...] | None = None  # what plan.progress() was last asked, and its answer:
        self._progress: Progress | None = None
        self.feedback_message = "mission under way"

    def update(self) -> Status:
        t = self.telemetry
        plan = self.registered("plan")
        if plan is not self._plan:  # a new plan (ChangeMission): its own progress, from what it wrote
            if self._plan is not None:
                self._last = self.optional("progress")
                self._highest = None
            self._plan = plan
        if self.optional("swapping"):
            # ChangeMission's new mission is on board, the plan not yet swapped: MISSION_CURRENT and
            # MISSION_ITEM_REACHED are of that one (read with this plan, its item 3 current was this one's final
            # item, and the mission ended).
            return self._unless_disarmed(t)
        current = t.mission_current_seq
        if current is not None and current >= len(plan.items):
            current = None  # not an item of this mission (a stale or invalid MISSION_CURRENT)
        if current is not None and (self._highest is None or current > self._highest):
            self._highest = current
        asked = (plan, t.mission_reached, self._highest)
        if asked != self._asked or self._progress is None:  # most ticks ask what the last one did
            self._asked, self._progress = asked, plan.progress(t.mission_reached, self._highest)
        progress = self._progress
        if self._last is not None and not set(self._last.reached) <= set(progress.reached):
            # Reached stays reached: a mission uploaded again forgets the MISSION_ITEM_REACHED heard before.
            done = tuple(sorted(set(self._last.reached) | set(progress.reached)))
            progress = Progress(len(done), progress.pois_total, progress.current_seq,
                                tuple(sorted(set(self._last.pois_unconfirmed) | set(progress.pois_unconfirmed))), done)
        reached, total = self._counted(progress)
        if progress != self._last:
            last = self._last
            if last is None or progress.pois_reached != last.pois_reached:
                new = set(progress.pois_unconfirmed) - set(last.pois_unconfirmed if last else ())
                if new:
                    log.warning("PoI %s passed while its MISSION_ITEM_REACHED was not heard (MISSION_CURRENT %s)",
                                ", ".join(map(str, sorted(new))), self._highest)
                log.info("%d/%d %s reached", reached, total, noun_for(total, "PoI"))
                self.feedback_message = f"{reached}/{total} {noun_for(total, 'PoI')} reached"
            self.bb.progress = progress
            self._last = progress
        if plan.lands and current is not None and current >= plan.end_seq:
            self.feedback_message = f"final item under way, {reached}/{total} {noun_for(total, 'PoI')} reached"
            return Status.SUCCESS
        if not plan.lands and (plan.end_seq in t.mission_reached or t.mission_state == mavlink.MISSION_STATE_COMPLETE):
            self.feedback_message = f"final item done, {reached}/{total} {noun_for(total, 'PoI')} reached"
            return Status.SUCCESS
        return self._unless_disarmed(t)

    def _unless_disarmed(self, t: Any) -> Status:
        """FAILURE once the vehicle, seen armed, is disarmed, or the timeout passed; else RUNNING."""
        self._seen_armed = self._seen_armed or t.armed
        if self._seen_armed and not t.armed:
            self.feedback_message = f"vehicle disarmed at item {t.mission_current_seq}, before the end of the mission"
            return Status.FAILURE
        if self.timed_out(self._started, self.p.timeout_s, "mission not finished"):
            return Status.FAILURE
        return Status.RUNNING

    def _counted(self, progress: Progress) -> tuple[int, int]:
        """(reached, total) of the flight's PoIs: the plan's, or after a change in flight as the summary counts
        them (executive.tree.run_result.pois_accounted)."""
        changes = self.optional("changes")
        if changes is None or not changes.history:
            return progress.pois_reached, progress.pois_total
        return len(changes.reached(progress)), changes.pois_total
