"""The latch every emergency condition shares.

An emergency that fired stays fired for the rest of the run: its branch name
is appended to the ``emergency`` key, and the mission branch never resumes.
Conditions do not fire once the vehicle has flown and is disarmed again: on
the ground after landing nothing is commanded.
"""

from __future__ import annotations

import logging

log = logging.getLogger("bt_exec.emergency")

EMERGENCY_KEYS = ("emergency", "emergency_detail")


def fired(bb, branch: str) -> bool:
    return branch in (bb.emergency or ())


def latch(bb, branch: str, reason: str) -> None:
    if fired(bb, branch):
        return
    bb.emergency = tuple(bb.emergency or ()) + (branch,)
    detail = dict(bb.emergency_detail or {})
    detail[branch] = reason
    bb.emergency_detail = detail
    log.warning("EMERGENCY %s: %s", branch, reason)


class FlightPhase:
    """Remembers whether the vehicle has flown, to tell pre-flight from post-flight."""

    def __init__(self):
        self.flown = False

    def post_flight(self, t) -> bool:
        if t.armed and not t.on_ground:
            self.flown = True
        return self.flown and not t.armed
