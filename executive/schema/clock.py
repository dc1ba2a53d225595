"""The time every part of bt-exec reads: the machine's own clocks, or one stepped clock.

A flight on the stepped clock (``--sim-clock stepped``, and every flight of a campaign) runs the executive and
the simulator in one thread on one simulated time, advanced step by step: the runner's ticks, the link's
timers, the protocol timeouts and the vehicle's physics all read it. Such a flight runs as fast as the CPU
allows and repeats exactly. Everything else reads the machine's clocks through the same functions, so code
never calls ``time.monotonic()`` or ``time.time()`` itself where a flight's behaviour depends on it.
"""

from __future__ import annotations

import time

# A stepped flight's wall-clock date: 2026-01-01 00:00:00 UTC (its logs carry it; the same seed, the same logs).
STEPPED_EPOCH = 1767225600.0


class MachineClock:
    """The machine's clocks (``time.monotonic``, ``time.time``)."""

    stepped = False

    def monotonic(self) -> float:
        return time.monotonic()

    def wall(self) -> float:
        return time.time()


class SteppedClock:
    """Simulated seconds since the flight began, moved on only by :meth:`advance`."""

    stepped = True

    def __init__(self, epoch: float = STEPPED_EPOCH) -> None:
        self.now = 0.0
        self.epoch = epoch

    def monotonic(self) -> float:
        return self.now

    def wall(self) -> float:
        return self.epoch + self.now

    def advance(self, dt: float) -> None:
        self.now += dt


_clock: MachineClock | SteppedClock = MachineClock()


def monotonic() -> float:
    """Seconds on a clock that never goes back (the stepped one's while a stepped flight runs)."""
    return _clock.monotonic()


def wall() -> float:
    """Seconds since the Unix epoch (a stepped flight's date while one runs)."""
    return _clock.wall()


def stepped() -> bool:
    return _clock.stepped


def use(clock: MachineClock | SteppedClock) -> MachineClock | SteppedClock:
    """Make ``clock`` the process's clock; returns the one it replaces (give it back with ``use`` again)."""
    global _clock
    old, _clock = _clock, clock
    return old
