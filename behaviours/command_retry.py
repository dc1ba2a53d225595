"""RetriedCommand: one command, asked again after a refusal, polled from a leaf's ``update()``.

Arm, Disarm and the emergency mode actions all ask the autopilot for
something it may refuse for a while (pre-arm checks, a mode not yet
possible): each keeps one of these instead of its own retry loop.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from typing import TYPE_CHECKING

from executive.mavlink.commands import CommandResult

if TYPE_CHECKING:  # the vehicle interface is a leaf's annotations only: a plugin's leaves load at every start-up
    from executive.mavlink.snapshot import Snapshot
    from executive.vehicle.interface import CommandHandle


def heartbeat_since(t: Snapshot, when: float) -> bool:
    """A HEARTBEAT came after ``when`` (the snapshot's clock): what it shows (armed, the mode) is the autopilot's
    word on a command sent at ``when``, its COMMAND_ACK lost or not."""
    return t.time - t.heartbeat_age_s > when


class Step(enum.Enum):
    IDLE = "idle"  # nothing under way; not due (or not wanted)
    PENDING = "pending"  # sent, no answer yet
    ACCEPTED = "accepted"  # the answer just came: MAV_RESULT_ACCEPTED
    REFUSED = "refused"  # the answer just came: refused, and will be asked again
    GAVE_UP = "gave_up"  # refused with a result not worth asking again for (or not in control)


class RetriedCommand:
    """Sends with ``send()`` when wanted and due: at first, then ``interval_s`` after each send.

    ``retry_on`` lists the results worth asking again for (None: every
    refusal). NOT_IN_CONTROL is never retried. A refusal that comes after
    ``interval_s`` is asked again at once. After an ACCEPTED answer the
    command is due again too, for callers that keep wanting it until the
    telemetry shows the effect (a mode change the HEARTBEAT does not show yet).
    """

    def __init__(self, interval_s: float, retry_on: frozenset[CommandResult] | None = None) -> None:
        self.interval_s = interval_s
        self.retry_on = retry_on
        self.request: CommandHandle | None = None
        self.result: CommandResult | None = None
        self.attempts = 0
        self._due = -math.inf

    def poll(self, now: float, send: Callable[[], CommandHandle], want: bool = True) -> Step:
        req = self.request
        if req is not None:
            if not req.finished:
                return Step.PENDING
            self.request = None
            self.result = req.result
            if req.accepted:
                return Step.ACCEPTED
            final = req.result is CommandResult.NOT_IN_CONTROL or (
                self.retry_on is not None and req.result not in self.retry_on)
            if final:
                return Step.GAVE_UP
            if want and now >= self._due:
                self._send(now, send)
            return Step.REFUSED
        if want and now >= self._due:
            self._send(now, send)
            return Step.PENDING
        return Step.IDLE

    def _send(self, now: float, send: Callable[[], CommandHandle]) -> None:
        self.request = send()
        self.attempts += 1
        self._due = now + self.interval_s

    def not_before(self, when: float) -> None:
        self._due = when

    def cancel(self) -> None:
        if self.request is not None:
            self.request.cancel()
            self.request = None
