"""MissionReplaced: the mission on board is no longer the executive's (another ground station uploaded its own)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Status
from behaviours.emergency import EmergencyCondition
from executive.mission.types import MissionPlan
from executive.schema.ports import reads
from executive.tree.blackboard import Emergency

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot

# After a write of ours (an upload, MISSION_SET_CURRENT, MISSION_START, the mission's mode) MISSION_CURRENT may
# show the item before it, and an upload's total the mission before it, for a message or two (1 Hz on PX4).
SETTLE_S = 3.0
# Items that send the mission back on purpose: a MISSION_CURRENT going back is then the plan's own.
JUMPS = (mavlink.MAV_CMD_DO_JUMP, getattr(mavlink, "MAV_CMD_DO_JUMP_TAG", 601))


class MissionReplaced(EmergencyCondition):
    """Fires when what the autopilot says of its mission is not the executive's plan: an operator on another
    link (QGroundControl, Mission Planner) uploaded a mission of their own, or sent the vehicle elsewhere in it.

    From then on the executive never commands again (``vehicle.relinquish``), as for a pilot's takeover: the
    guard's branch watches the landing. What shows it, from the telemetry snapshot (``executive.mavlink.telemetry``
    gathers it; our own uploads, MISSION_SET_CURRENT, MISSION_START and mission-mode commands are told apart there):

    - a "Flight plan received" (ArduPilot) that no upload of ours accounts for;
    - MISSION_CURRENT's ``total`` (PX4; ArduPilot from 4.3) not the item count of our last upload (the plan's
      when there was none: a mission attached to in flight);
    - MISSION_CURRENT going back, in flight, with nothing sent by us (measured on ArduCopter 4.1 SITL, which says
      nothing of another link's upload on ours: its current item went from 4 to 1), unless the plan jumps;
    - MISSION_CURRENT or MISSION_ITEM_REACHED at an item the plan does not have.

    While an upload of ours is under way, after one was refused (or never acked: what is on board is then not
    known, and UploadMission or ChangeMission says so), and until a MISSION_CURRENT comes ``SETTLE_S`` after a
    write of ours, MISSION_CURRENT is not held to the plan (on a loaded link it may lag). Watched once there is a plan
    (from the upload on: a mission replaced before take-off would fly too) and while the executive is in control
    (after a pilot's takeover PilotOverride is in charge).

    Reads ``telemetry``, ``emergency``, ``mission_plan``. Writes ``emergency``, ``emergency_detail``. Acts
    through the vehicle interface (``relinquish``).

    SUCCESS: replaced (now or earlier). FAILURE: the mission on board is the executive's.
    """

    branch = Emergency.MISSION_REPLACED
    acts = True
    ports = (
        reads("plan", "mission_plan", of=MissionPlan, doc="the mission the executive uploaded", optional=True),
    )

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._writes: int | None = None
        self._reboots = 0
        self._plans = 0
        self._highest: int | None = None
        self._plan: MissionPlan | None = None

    def update(self) -> Status:
        if self.fired:
            return Status.SUCCESS
        t = self.telemetry
        plan: MissionPlan | None = self.optional("plan")
        if plan is None or not self.vehicle.in_control or not t.link_ok or self.post_flight(t):
            self._writes = None
            return Status.FAILURE
        if (t.own_mission_writes, t.autopilot_reboots) != (self._writes, self._reboots) or plan is not self._plan:
            self._writes, self._reboots, self._plan = t.own_mission_writes, t.autopilot_reboots, plan
            self._plans, self._highest = t.foreign_plans, None
        why = self._replaced(t, plan)
        if why is None:
            return Status.FAILURE
        self.latch(why)
        self.vehicle.relinquish(f"the mission was replaced: {why}")
        self.feedback_message = why
        return Status.SUCCESS

    def _replaced(self, t: Snapshot, plan: MissionPlan) -> str | None:
        # Our last upload's count, not the plan's: ChangeMission writes the new plan only once it read it back.
        count = t.own_mission_count if t.own_mission_count is not None else len(plan.items)
        if t.foreign_plans > self._plans:
            return "the autopilot said \"Flight plan received\" for a mission the executive did not upload"
        # MISSION_CURRENT is held to the plan once one came SETTLE_S after our last write (or its MISSION_ACK).
        if t.own_upload_open or t.own_upload_refused or (t.own_mission_write_time is not None and (
                t.mission_current_time is None or t.mission_current_time - t.own_mission_write_time < SETTLE_S)):
            return None
        if t.mission_total is not None and t.mission_total != count:
            return (f"the autopilot's mission has {t.mission_total} items (MISSION_CURRENT.total), the "
                    f"executive uploaded {count}: another station uploaded its own")
        beyond = [s for s in t.mission_reached if s >= count]
        if beyond:
            return f"MISSION_ITEM_REACHED {beyond[0]}, beyond the executive's {count} items"
        current = t.mission_current_seq
        if current is None or not t.armed or t.on_ground:
            return None
        if current >= count:
            return f"MISSION_CURRENT {current}, beyond the executive's {count} items"
        highest = self._highest
        if highest is not None and current < highest and highest < plan.end_seq and \
                not any(item.command in JUMPS for item in plan.items):
            return (f"MISSION_CURRENT went back from item {highest} to {current} with nothing sent by the "
                    "executive: another station's mission, or its \"set current item\"")
        if highest is None or current > highest:
            self._highest = current
        return None
