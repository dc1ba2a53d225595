"""The link's one state: up or lost, by the autopilot's HEARTBEAT (the telemetry store keeps it, under its lock;
the link acts on its changes)."""

from __future__ import annotations

import enum
import math


class LinkChange(enum.Enum):
    """A step of the link's state (:class:`LinkState`), for the link to act on (ask for the streams, or forget
    them)."""

    FOUND = "found"  # the autopilot's first HEARTBEAT
    BACK = "back"  # a HEARTBEAT after an outage
    LOST = "lost"  # no HEARTBEAT for the link timeout: an outage, counted


class LinkState:
    """Whether the autopilot's link is up, by its HEARTBEATs: the one place that says so.

    Up from the first HEARTBEAT; lost (and counted) when none came for ``timeout_s``; back at the next. Its
    changes queue for the link (:meth:`take_changes`), in order, whoever noticed them: the reader thread's check
    or a snapshot. Not thread-safe: the store's lock guards it.
    """

    def __init__(self, timeout_s: float) -> None:
        self.timeout_s = timeout_s
        self.up = False
        self.outages = 0
        self.last_heartbeat: float | None = None
        self._changes: list[LinkChange] = []

    def heartbeat(self, now: float) -> None:
        self.last_heartbeat = now
        if not self.up:
            self.up = True
            self._changes.append(LinkChange.BACK if self.outages else LinkChange.FOUND)

    def age(self, now: float) -> float:
        return math.inf if self.last_heartbeat is None else now - self.last_heartbeat

    def check(self, now: float) -> bool:
        """The heartbeat is overdue: lost (and counted) now. Returns whether it was lost by this call."""
        if self.up and self.age(now) > self.timeout_s:
            self.up = False
            self.outages += 1
            self._changes.append(LinkChange.LOST)
            return True
        return False

    def take_changes(self) -> list[LinkChange]:
        changes, self._changes = self._changes, []
        return changes
