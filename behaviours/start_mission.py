"""StartMission: mission mode, then MAV_CMD_MISSION_START; armed again if the autopilot disarmed on the ground."""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING, Any

from behaviours.arm import RETRYABLE as ARM_RETRYABLE
from behaviours.base import Leaf, Status
from behaviours.command_retry import RetriedCommand, Step, heartbeat_since
from executive.mavlink.commands import CommandResult
from executive.schema.ports import Port, reads
from executive.vehicle.interface import CommandHandle

if TYPE_CHECKING:
    from executive.mavlink.snapshot import Snapshot

log = logging.getLogger("bt_exec.behaviours")

# ArduCopter disarms a vehicle armed on the ground that does not take off within DISARM_DELAY (10 s by default).
DISARMED_ITSELF = "an autopilot disarms a vehicle left armed on the ground: ArduCopter after DISARM_DELAY, 10 s"
# MAV_RESULT_TEMPORARILY_REJECTED: "valid, but cannot be executed at this time; retrying later should work". Asked
# again soon: the vehicle sits armed on the ground meanwhile, and DISARM_DELAY is counting. FAILED is asked again
# too, at most FAILED_RETRIES times: ArduCopter answers MISSION_START FAILED when it cannot enter AUTO at that
# moment, and a COMMAND_ACK result MAV_RESULT does not define is taken as FAILED (CommandResult.from_ack).
RETRYABLE = frozenset({CommandResult.TEMPORARILY_REJECTED, CommandResult.FAILED})
FAILED_RETRIES = 2
DISARMED_ANSWERS = frozenset({CommandResult.FAILED, CommandResult.DENIED})
RETRY_S = 0.5
# A vehicle disarmed by its autopilot on the ground before the mission started has flown nothing: armed again,
# at most REARMS times. The HEARTBEAT (1 Hz) may not show an arming for a while: not armed ARMED_SHOWN_S after the
# arming was accepted, it counts as disarmed.
REARMS = 2
ARMED_SHOWN_S = 3.0


class StartMission(Leaf):
    """Starts the uploaded mission on an armed vehicle.

    Sets the mission mode (ArduPilot AUTO, PX4 MISSION), then sends
    MAV_CMD_MISSION_START; each is checked against its COMMAND_ACK (never a
    MISSION_ACK, which belongs to the mission protocol).

    A vehicle that disarms on the ground before the mission started (ArduCopter's DISARM_DELAY while an ack was
    lost) flew nothing. So did one whose MISSION_START is refused as a disarmed vehicle's is (ArduCopter FAILED,
    PX4 DENIED) while no HEARTBEAT has shown it armed. Either is armed again as Arm does (the arming mode, then
    MAV_CMD_COMPONENT_ARM_DISARM, each retried every 0.5 s while refused for now), at most twice, and said (the
    log, the feedback); then the mission mode and MISSION_START again. Never in the air. A step whose effect a
    HEARTBEAT sent after it shows (the arming mode, armed, the mission's mode while armed) is done, its
    COMMAND_ACK lost or not.

    Attached in the air (``in_flight_at_start``: the mission on board was
    read back and is this one), nothing is commanded: the autopilot flies on
    in whatever mode it is, and the monitoring takes up from MISSION_CURRENT.
    But where this run armed the vehicle itself (a start of this leaf's own, or
    Arm's, cut short: a link outage halted it, and the stages before it, run
    again, took the vehicle for one to attach to), the mission is started while
    the vehicle is still on the ground: attached there, ArduCopter armed in AUTO
    waited for a MISSION_START nobody sent, disarmed itself, and the run waited
    for ever (campaign seed 1, flight 430).

    Reads ``telemetry``, ``in_flight_at_start`` (optional). Writes nothing. Acts through the vehicle interface.

    A TEMPORARILY_REJECTED answer is asked again every 0.5 s within ``timeout_s`` (counted again from each
    re-arm); a FAILED one (or one MAV_RESULT does not define) twice at most.

    RUNNING: waiting for an ack, to ask again, or arming again. SUCCESS: both accepted, or attached in the air.
    FAILURE: either refused (other than for now) or unanswered, the vehicle disarmed a third time (or in the air),
    or ``timeout_s``.
    """

    acts = True
    ports = (Port("timeout_s", float, 10.0, "give up after this long", minimum=0.0),
             reads("in_flight", "in_flight_at_start", of=bool, doc="attached in the air: not commanded", optional=True))

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self._began = False  # a start of its own begun in this run (a halt may have cut it short)

    def initialise(self) -> None:
        self._started = self.now
        # This run armed it: this leaf began a start, or a mode was commanded (Arm's, before its arming).
        ours = self._began or self.vehicle.mode_state()[0] is not None
        self._attached = bool(self.optional("in_flight")) and not (ours and self.telemetry.on_ground)
        if self._attached:
            self.feedback_message = f"attached in {self.telemetry.mode}: not commanded"
            return
        self._began = True
        self._seen_armed = False
        self._armed_at = self.now  # Arm's ACCEPTED came just before this leaf started
        self._rearms = 0
        self._failed = 0
        self._unseen = False  # MISSION_START refused, waiting for a HEARTBEAT since to say whether it is armed
        self._step = "mode"
        self._begin_step("mode")
        self.feedback_message = f"setting {self.vehicle.modes.mission}"

    def _begin_step(self, step: str) -> None:
        self._step = step
        self._step_at = self.now
        self._failed = 0
        self._command = RetriedCommand(RETRY_S, ARM_RETRYABLE if step.startswith("rearm") else RETRYABLE)
        self.cancel_on_halt = [self._command]
        self._command.poll(self.now, self._send)

    def _send(self) -> CommandHandle:
        vehicle = self.vehicle
        if self._step == "rearm_mode":
            return vehicle.set_mode(vehicle.modes.arm)
        if self._step == "rearm":
            return vehicle.arm()
        return vehicle.set_mode(vehicle.modes.mission) if self._step == "mode" else vehicle.start_mission()

    def _what(self) -> str:
        modes = self.vehicle.modes
        return {"rearm_mode": f"{modes.arm} (to arm again)", "rearm": "arming again", "mode": modes.mission,
                "start": "MISSION_START"}[self._step]

    def update(self) -> Status:
        t = self.telemetry
        if self._attached:
            return Status.SUCCESS
        # The HEARTBEAT may not show the arming yet; a disarm after it did (or long after the ACCEPTED) is one.
        self._seen_armed = self._seen_armed or t.armed
        if self._unseen:  # MISSION_START refused as a disarmed vehicle's is, no HEARTBEAT since to say
            if heartbeat_since(t, self._step_at):
                self._unseen = False
                if not t.armed:
                    return self._disarmed()
                self._begin_step("start")  # armed after all: asked again
                self.feedback_message = "starting the mission"
                return Status.RUNNING
            if self.timed_out(self._started, self.p.timeout_s, "no HEARTBEAT since MISSION_START was refused"):
                return Status.FAILURE
            return Status.RUNNING
        arming = self._step.startswith("rearm")
        if not arming and not t.armed and (self._seen_armed or self.now - self._armed_at >= ARMED_SHOWN_S):
            return self._disarmed()
        what = self._what()
        if self.timed_out(self._started, self.p.timeout_s, f"no answer to {what}"):
            if self._command.result is not None and self._command.result is not CommandResult.ACCEPTED:
                self.feedback_message = f"{what} refused: {self._command.result.name} (for {self.p.timeout_s:g} s)"
            return Status.FAILURE
        step = self._command.poll(t.time, self._send)
        if step in (Step.PENDING, Step.IDLE, Step.REFUSED) and self._shown(t):
            # Its effect in a HEARTBEAT sent after the command: the autopilot did it and its COMMAND_ACK was lost
            # (PX4 SITL on a loaded machine answered nothing for 8 s while its HEARTBEAT showed it armed).
            log.info("%s: shown by the HEARTBEAT without an answer; going on", self._what())
            self._command.cancel()
            modes = self.vehicle.modes
            if self._step in ("mode", "rearm_mode"):
                self.vehicle.mode_shown(modes.mission if self._step == "mode" else modes.arm)
            step = Step.ACCEPTED
        result = self._command.result
        if step in (Step.REFUSED, Step.GAVE_UP) and result in DISARMED_ANSWERS and self._step == "start" \
                and not t.armed:
            # The HEARTBEAT never showed the arming, and MISSION_START was refused as a disarmed vehicle's is
            # (ArduCopter FAILED, PX4 DENIED): the refusal is the disarm, armed again as one seen; once a HEARTBEAT
            # that came since MISSION_START was sent says disarmed. An older one, from before the arming, says
            # nothing (campaign seed 1, flight 205: taken so, GUIDED and an arming were sent while the
            # MISSION_START asked again took off).
            if heartbeat_since(t, self._step_at):
                return self._disarmed()
            if step is Step.GAVE_UP:  # not asked again (PX4's DENIED): until a HEARTBEAT says which
                self._unseen = True
                self.feedback_message = f"MISSION_START refused ({result.name if result else '?'}): waiting for " \
                                        f"a HEARTBEAT to show whether it is armed"
                return Status.RUNNING
            # Else asked again already (ArduCopter's FAILED), as any refusal: its answer says.
        if step is Step.REFUSED and result is CommandResult.FAILED and not arming:
            self._failed += 1
            if self._failed >= FAILED_RETRIES:  # the next FAILED is the last
                self._command.retry_on = frozenset({CommandResult.TEMPORARILY_REJECTED})
        if step is Step.GAVE_UP:
            self.feedback_message = f"{what} refused: {result.name if result is not None else '?'}"
            return Status.FAILURE
        if step is Step.REFUSED:
            self.feedback_message = f"{what} refused for now ({result.name if result else '?'}): asking again"
            return Status.RUNNING
        if step is not Step.ACCEPTED:
            return Status.RUNNING
        following = {"rearm_mode": "rearm", "rearm": "mode", "mode": "start"}.get(self._step)
        if following is None:
            self.feedback_message = "mission started" + (f" (armed again {self._rearms}x)" if self._rearms else "")
            return Status.SUCCESS
        if self._step == "rearm":
            self._armed_at, self._seen_armed = self.now, False
        self._begin_step(following)
        self.feedback_message = "arming again" if following == "rearm" else (
            f"setting {self.vehicle.modes.mission}" if following == "mode" else "starting the mission")
        return Status.RUNNING

    def _shown(self, t: Snapshot) -> bool:
        """The step's effect in a HEARTBEAT that came after the step began: armed again, or in the step's mode
        (armed, for the mission's). MISSION_START's effect has no such sign: only its answer says."""
        if not heartbeat_since(t, self._step_at):
            return False
        modes = self.vehicle.modes
        if self._step == "rearm":
            return t.armed
        if self._step == "rearm_mode":
            return t.mode == modes.arm
        return self._step == "mode" and t.armed and t.mode == modes.mission

    def _disarmed(self) -> Status:
        """Disarmed before the mission started: armed again on the ground, at most REARMS times."""
        t = self.telemetry
        said = f"vehicle disarmed before the mission started ({DISARMED_ITSELF})"
        if not t.on_ground:
            self.feedback_message = said + ", not on the ground"
            return Status.FAILURE
        if self._rearms >= REARMS:
            self.feedback_message = f"{said}, after arming again {REARMS} times"
            return Status.FAILURE
        self._rearms += 1
        self._command.cancel()
        self._started = self.now
        self.feedback_message = f"{said}: nothing flew, arming again ({self._rearms} of {REARMS})"
        log.warning("%s", self.feedback_message)
        self._begin_step("rearm_mode")
        return Status.RUNNING
