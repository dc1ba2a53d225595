"""EndMission: after a mission whose last item does not land, bring the vehicle down as the mission says."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step
from executive.autopilots.modes import ModeRole
from executive.mission.types import END_ACTIONS, MissionPlan
from executive.schema.ports import Port, reads

RETRY_S = 2.0


class EndMission(Leaf):
    """A built mission ends with RTL or LAND; a mission file flown as it is
    may not, and then the autopilot holds after its last item (ArduCopter in
    AUTO, PX4 in AUTO.LOITER) until someone acts. This leaf acts: once the last
    item is reached (its MISSION_ITEM_REACHED, or MISSION_CURRENT's
    mission_state COMPLETE) it switches to RTL or LAND as ``end`` says, asking
    again every 2 s until the HEARTBEAT shows the mode.

    Reads ``telemetry``, ``mission_plan``. Writes nothing. Acts through the
    vehicle interface.

    SUCCESS: the plan lands by itself, or the mode for ``end`` is shown.
    RUNNING: flying the last item, or switching. FAILURE: the executive is
    not in control (a pilot took over), or ``timeout_s`` (0: never).
    """

    acts = True
    ports = (
        reads("plan", "mission_plan", of=MissionPlan, doc="the mission flying"),
        Port("end", str, "rtl", "rtl: come home and land; land: land where the last item left it",
             choices=END_ACTIONS),
        Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._command = RetriedCommand(RETRY_S)
        self.cancel_on_halt = [self._command]
        self.feedback_message = "mission ends on the ground" if self.bb.plan.lands else "flying the last item"

    def update(self) -> Status:
        plan = self.bb.plan
        if plan.lands:
            return Status.SUCCESS
        t = self.telemetry
        mode = self.vehicle.modes[ModeRole(self.p.end)]
        if t.mode == mode:
            self.feedback_message = f"{mode} after the mission's last item"
            return Status.SUCCESS
        if self.timed_out(self._started, self.p.timeout_s, "mission's last item not finished"):
            return Status.FAILURE
        done = plan.end_seq in t.mission_reached or t.mission_state == mavlink.MISSION_STATE_COMPLETE
        if not done or not t.link_ok:
            return Status.RUNNING
        step = self._command.poll(t.time, lambda: self.vehicle.set_mode(mode))
        if step is Step.GAVE_UP:
            self.feedback_message = f"{mode}: executive not in control"
            return Status.FAILURE
        self.feedback_message = f"last item done: switching to {mode}" if step is not Step.REFUSED else (
            f"{mode} refused, asking again")
        return Status.RUNNING
