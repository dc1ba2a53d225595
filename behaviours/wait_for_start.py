"""WaitForStart: hold the take-off until a program beside bt-exec says go (an input the tree declares)."""

from __future__ import annotations

import logging
from typing import Any

from behaviours.base import Leaf, Status
from executive.schema.ports import Port, reads

log = logging.getLogger("bt_exec.behaviours")


class WaitForStart(Leaf):
    """Waits, before anything is uploaded or armed, until a boolean input is true: an input the tree declares
    (``inputs:``), set through the onboard API (``PUT /api/v1/inputs/NAME``). The fleet's coordinator starts
    every vehicle's executive with it first, and sets it on all of them once every one has found its autopilot,
    so that no vehicle flies when another cannot be reached. It commands nothing.

    A hold that lapses (``hold``, optional: the fleet's ``fleet_hold``): a number other than 0 says the fleet is
    released but this vehicle waits to take off in turn; whoever holds it renews the hold by changing the number.
    Unchanged for ``hold_lease_s`` (its coordinator stopped renewing it: it died), the hold has lapsed and the
    take-off goes ahead as if started, said in the log: the vehicle flies its part without its coordinator.

    Reads ``telemetry``, ``start``, ``hold``. Writes nothing.

    RUNNING: the input is false (a hold, if any, renewed within ``hold_lease_s``). SUCCESS: it is true, or a
    hold lapsed. FAILURE: ``timeout_s`` (0: never) passed first.
    """

    ports = (
        reads("start", "start", of=bool, doc="the input that releases the take-off (remap it to the tree's input)"),
        reads("hold", "hold", of=int, optional=True,
              doc="released, held to take off in turn while not 0; renewed by each change of the number"),
        Port("hold_lease_s", float, 0.0, "a hold unchanged this long lapses: take off (0: it never lapses)",
             minimum=0.0),
        Port("timeout_s", float, 0.0, "give up after this long (0: never)", minimum=0.0),
    )

    def initialise(self) -> None:
        self._started = self.now
        self._hold: Any = None  # the hold's number last seen, and since when (this leaf's clock)
        self._hold_since = self.now
        self.feedback_message = "waiting for the start"

    def update(self) -> Status:
        if self.bb.start:
            self.feedback_message = "started"
            return Status.SUCCESS
        hold = self.optional("hold")
        if hold != self._hold:
            self._hold, self._hold_since = hold, self.now
            if hold:
                self.feedback_message = "released; held to take off in turn"
        if hold and self.p.hold_lease_s and self.now - self._hold_since >= self.p.hold_lease_s:
            log.warning("the hold to take off in turn lapsed (not renewed for %g s): taking off", self.p.hold_lease_s)
            self.feedback_message = "hold lapsed: taking off"
            return Status.SUCCESS
        if self.timed_out(self._started, self.p.timeout_s, "no start was given"):
            return Status.FAILURE
        return Status.RUNNING
