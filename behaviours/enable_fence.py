"""EnableFence: the autopilot's own fence parameters set, each confirmed, before arming."""

from __future__ import annotations

import logging

from behaviours.base import Leaf, Status
from executive.mavlink.parameters import ParamResult
from executive.mission.fence import AutopilotFence
from executive.schema.ports import Output, reads, writes
from executive.tree.blackboard import MissionContext
from executive.vehicle.fence import fence_parameters, fence_switch
from executive.vehicle.interface import ParameterHandle

log = logging.getLogger("bt_exec.behaviours")


class EnableFence(Leaf):
    """Makes the autopilot enforce the mission's fence itself: with autopilot_fence enable each fence
    parameter (executive.vehicle.fence: ArduPilot FENCE_TYPE, FENCE_ACTION, FENCE_ALT_MAX, FENCE_RADIUS,
    then FENCE_ENABLE; PX4 GF_MAX_HOR_DIST, GF_MAX_VER_DIST, GF_ACTION) is read and, where it differs, set with
    PARAM_SET and confirmed by its PARAM_VALUE. A parameter that is right already is never written. With
    upload nothing is written, and the autopilot's fence must be on (FENCE_ENABLE 1, GF_ACTION not 0). With
    off, or a mission without a fence, nothing is done.

    Reads ``telemetry``, ``mission`` (its geofence and autopilot_fence). Writes ``fence_parameters`` (name:
    value, of each parameter written). Acts through the vehicle interface.

    RUNNING: reading or writing. SUCCESS: the autopilot enforces the fence (or nothing was asked). FAILURE: a
    parameter refused (the autopilot kept its own value) or unanswered, or with ``upload``, its fence is off.
    """

    acts = True
    ports = (
        reads("mission", "mission", of=MissionContext, doc="the mission, whose fence the autopilot enforces"),
        writes("written", "fence_parameters", of=dict[str, float], role=Output.FENCE_PARAMETERS,
               doc="each parameter written, and its value"),
    )

    def initialise(self) -> None:
        context = self.bb.mission
        self._mode = context.autopilot_fence
        self._requests: list[ParameterHandle] = []
        self._check_only = False
        self.bb.written = {}
        if self._mode is AutopilotFence.OFF or not context.geofence.defined:
            self.feedback_message = ("autopilot_fence off: its parameters are left alone"
                                     if self._mode is AutopilotFence.OFF else "no fence defined")
            return
        autopilot = self.vehicle.flavour
        if self._mode is AutopilotFence.UPLOAD:
            switch = fence_switch(autopilot)
            if switch is not None:
                self._check_only = True
                self._requests = [self.vehicle.parameter(switch.name)]
                self._off = switch.off
        else:
            self._requests = [self.vehicle.parameter(name, value)
                              for name, value in fence_parameters(autopilot, context.geofence)]
        self.cancel_on_halt = list(self._requests)
        self.feedback_message = ("checking the autopilot's fence is on" if self._check_only
                                 else f"setting {len(self._requests)} fence parameters")
        if not self._requests:
            self.feedback_message = f"{autopilot or 'this autopilot'} has no fence parameters bt-exec knows"

    def update(self) -> Status:
        if not all(r.finished for r in self._requests):
            return Status.RUNNING
        for r in self._requests:
            if r.result not in (ParamResult.WRITTEN, ParamResult.UNCHANGED):
                held = f", it holds {r.value_now:g}" if r.value_now is not None else ""
                self.feedback_message = f"parameter {r.name}: {r.result}{held}"
                return Status.FAILURE
        if self._check_only:
            r = self._requests[0]
            if r.value_now in self._off:
                self.feedback_message = (f"the autopilot's fence is off ({r.name} {r.value_now:g}): "
                                         f"autopilot_fence upload refuses to fly")
                return Status.FAILURE
            self.feedback_message = f"the autopilot's fence is on ({r.name} {r.value_now:g})"
            return Status.SUCCESS
        written = {r.name: float(r.value_now) for r in self._requests
                   if r.result is ParamResult.WRITTEN and r.value_now is not None}
        self.bb.written = written
        if self._requests:
            self.feedback_message = (f"fence on: wrote {', '.join(f'{k} {v:g}' for k, v in written.items())}"
                                     if written else "fence on: every parameter was right already")
        return Status.SUCCESS
