"""PilotOverride: someone else changed the flight mode."""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.base import Status
from behaviours.emergency import EmergencyCondition
from executive.mission.types import MissionPlan
from executive.schema.ports import Port, reads
from executive.tree.blackboard import Emergency

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot

log = logging.getLogger("bt_exec.emergency")

# Modes ArduPilot's and PX4's own failsafes switch to.
FAILSAFE_MODES = {"RTL", "LAND", "SMART_RTL", "AUTO_RTL", "BRAKE", "RTGS"}
# The heartbeat may lag a COMMAND_ACK; the old mode is tolerated this long.
MODE_SETTLE_S = 5.0
# PX4's HEARTBEAT may show AUTO.RTL before its MISSION_CURRENT (1 Hz) shows the RTL item as current.
MISSION_END_GRACE_S = 3.0


class PilotOverride(EmergencyCondition):
    """Fires when the autopilot's mode changes to one the executive did not command.

    That is an RC pilot taking over, or the autopilot's own failsafe switching
    to RTL/LAND. From then on the executive never commands again
    (``vehicle.relinquish``): it never fights the pilot or the autopilot.
    Only watched once the executive has commanded a mode; until the HEARTBEAT
    shows an accepted change, for ``MODE_SETTLE_S``, the mode shown before it
    and any mode the previous command allowed are tolerated as the HEARTBEAT
    catching up. ``also_allowed`` names modes the autopilot may
    switch to by itself in this mission.

    A mode the mission itself causes is not an override: PX4 leaves
    AUTO.MISSION for AUTO.RTL when its RTL item runs, and for AUTO.LOITER after
    a last item that does not return. Such a mode (the autopilot's
    ``mission_end``) is the mission's own while MISSION_CURRENT shows the
    plan's final item, or the mission complete; for ``MISSION_END_GRACE_S``
    the leaf waits for MISSION_CURRENT to say so.

    Nor is a late copy of the executive's own command. A mode request that
    ended without an accepted COMMAND_ACK (timed out, or replaced by the next
    request while it was still being retried) may still reach the autopilot
    after the request that replaced it: seen on PX4 SITL under load, a
    MISSION sent before LOITER showing after it. For ``MODE_SETTLE_S`` after
    such a request ended, its mode is taken as the executive's own: where a
    newer request replaced it, the commanded mode is asked for again, once,
    and the leaf stays quiet while that request is pending (shown a second
    time, it is an override); where it was the executive's last request (it
    timed out, or its leaf was halted by a link outage: an emergency's LAND),
    its mode is what the executive last asked for, and is taken as commanded
    until the next request.

    Reads ``telemetry``, ``emergency``, ``mission_plan`` (when there is one). Writes
    ``emergency``, ``emergency_detail``. Acts through the vehicle interface (its
    commanded mode; ``relinquish``).

    Quiet once another branch handed off (MissionReplaced: another station's mission, which may end in a mode
    of its own).

    SUCCESS: taken over (now or earlier). FAILURE: the executive is in control, or handed off already.
    """

    branch = Emergency.PILOT_OVERRIDE
    acts = True
    ports = (
        reads("plan", "mission_plan", of=MissionPlan,
              doc="the mission flying: its final item is where the autopilot may change mode",
              optional=True),
        Port("also_allowed", list, (), "modes the autopilot may enter by itself"),
    )

    def __init__(self, name: str | None = None, **params: Any) -> None:
        super().__init__(name, **params)
        self._tracking: str | None = None
        self._confirmed = False
        self._since = 0.0
        self._from: str | None = None
        self._previous: str | None = None
        self._last_mode: str | None = None
        self._end_mode_since: float | None = None
        self._watched_pending: str | None = None
        self._unconfirmed: dict[str, tuple[float, bool]] = {}  # mode: when its request ended, whether replaced
        self._adopted: str | None = None  # our last request's mode, shown after it ended unacknowledged

    def update(self) -> Status:
        if self.fired:
            return Status.SUCCESS
        t = self.telemetry
        commanded, pending = self.vehicle.mode_state()
        mode = t.mode
        last, self._last_mode = self._last_mode, mode
        # Not in control: another branch handed off already (MissionReplaced), and watches.
        if commanded is None or not t.link_ok or self.post_flight(t) or not self.vehicle.in_control:
            return Status.FAILURE
        self._note_unconfirmed(commanded, pending, t.time)
        if commanded != self._tracking:
            self._previous = self._tracking
            self._tracking, self._confirmed, self._since, self._from = commanded, False, t.time, last
            self._adopted = None
        if mode == self._adopted:
            return Status.FAILURE
        if mode == commanded:
            self._confirmed = True
            return Status.FAILURE
        if pending is not None or mode in self.p.also_allowed:
            return Status.FAILURE
        if self._own_late_command(mode, commanded, t.time):
            return Status.FAILURE
        if not self._confirmed and t.time - self._since < MODE_SETTLE_S and (
                mode in (self._from, self._previous)
                or (self._previous is not None and self._mission_own(t, self._previous))):
            return Status.FAILURE
        if self._mission_own(t, commanded):
            return Status.FAILURE
        failsafe = next((s for s in reversed(t.statustext) if "failsafe" in s.lower()), None)
        if failsafe:
            who = f"autopilot failsafe ({failsafe}) switched to {mode}"
        elif mode in FAILSAFE_MODES:
            who = f"autopilot or pilot switched to {mode}"
        else:
            who = f"pilot switched to {mode}"
        self.latch(f"{who} (executive had commanded {commanded})")
        self.vehicle.relinquish(who)
        self.feedback_message = who
        return Status.SUCCESS

    def _note_unconfirmed(self, commanded: str, pending: str | None, now: float) -> None:
        """Remember a mode request that stopped pending without becoming the commanded mode."""
        watched, self._watched_pending = self._watched_pending, pending
        # A newer request (pending, or already accepted): every one that ended before it was replaced.
        newer = (pending is not None and pending != watched) or commanded != self._tracking
        if newer:
            self._unconfirmed = {m: (since, True) for m, (since, _) in self._unconfirmed.items()
                                 if m not in (pending, commanded)}
            self._adopted = None
        if watched is not None and watched != pending and watched != commanded:
            self._unconfirmed[watched] = (now, newer)
        for mode, (since, _) in list(self._unconfirmed.items()):
            if now - since >= MODE_SETTLE_S:
                del self._unconfirmed[mode]

    def _own_late_command(self, mode: str | None, commanded: str, now: float) -> bool:
        """``mode`` is a late copy of an unconfirmed request of ours: replaced by a newer one, ask for
        ``commanded`` again, once; our last request, take it as commanded."""
        if mode is None or mode not in self._unconfirmed:
            return False
        _, replaced = self._unconfirmed.pop(mode)
        if not replaced:  # nothing asked since: the mode is what the executive last asked for
            log.warning("%s shown after its request ended unacknowledged: our own last request, taken as commanded",
                        mode)
            self._adopted = mode
            self.feedback_message = "our own last mode request, shown after it ended"
            return True
        log.warning("%s shown after %s was commanded: a late copy of our own request; asking %s again",
                    mode, commanded, commanded)
        self.vehicle.set_mode(commanded)
        self.feedback_message = "our own late mode request crossed the last one"
        return True

    def _mission_own(self, t: Snapshot, commanded: str) -> bool:
        """The mode is one the mission's own end causes (see the class docstring)."""
        modes = self.vehicle.modes
        if commanded != modes.mission or t.mode not in modes.mission_end:
            self._end_mode_since = None
            return False
        plan = self.optional("plan")
        at_end = t.mission_state == mavlink.MISSION_STATE_COMPLETE or (
            plan is not None and t.mission_current_seq is not None and t.mission_current_seq >= plan.end_seq)
        if at_end:
            if self.feedback_message != "the mission's own end":
                self.feedback_message = "the mission's own end"
            return True
        if self._end_mode_since is None:
            self._end_mode_since = t.time
        return t.time - self._end_mode_since < MISSION_END_GRACE_S
