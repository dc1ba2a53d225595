"""When the tree ticks: at its rate, or early (rationed) when a safety-relevant field changes or a command is
answered; on the flight's clock, which a test or a stepped flight may keep."""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

from executive.schema.clock import monotonic

# Early ticks (a safety change, an answered command) are rationed: up to EARLY_TICK_BURST at once, then one per
# MIN_TICK_GAP_S, so a field that flaps cannot tick the tree flat out, while a change that comes right after
# another (the mode, then the charge below critical) is still served at once.
MIN_TICK_GAP_S = 0.01
EARLY_TICK_BURST = 3


class _EarlyTicks:
    """The ration of early ticks: a token bucket of EARLY_TICK_BURST, refilled one per MIN_TICK_GAP_S."""

    def __init__(self, now: float) -> None:
        self.tokens = float(EARLY_TICK_BURST)
        self._at = now

    def _refill(self, now: float) -> None:
        self.tokens = min(float(EARLY_TICK_BURST), self.tokens + (now - self._at) / MIN_TICK_GAP_S)
        self._at = now

    def wait_s(self, now: float) -> float:
        """How long until an early tick may run (0: now)."""
        self._refill(now)
        return 0.0 if self.tokens >= 1.0 - 1e-9 else (1.0 - self.tokens) * MIN_TICK_GAP_S

    def spend(self, now: float) -> None:
        self._refill(now)
        self.tokens = max(0.0, self.tokens - 1.0)


def _event_wait(event: threading.Event, timeout: float) -> bool:
    return event.wait(timeout)


@dataclass(frozen=True)
class TickTiming:
    """The time a run keeps: ``tick_hz`` ticks a second on ``clock``, waiting between them with
    ``wait(event, timeout) -> woken``. Flight: the monotonic clock; tests a simulated one; a stepped flight its
    steps (executive.campaign.stepped)."""

    tick_hz: float = 10.0
    clock: Callable[[], float] = monotonic
    wait: Callable[[threading.Event, float], bool] = _event_wait


class TickScheduler:
    """When the next tick runs. :attr:`wake`, set by the link when a safety-relevant field changes (or by a
    request), ticks early, within the ration."""

    def __init__(self, timing: TickTiming) -> None:
        self.period = 1.0 / timing.tick_hz
        self.clock = timing.clock
        self._wait = timing.wait
        self.wake = threading.Event()
        self.tick_times: deque[float] = deque(maxlen=1000)
        self._next = 0.0
        self._ration = _EarlyTicks(0.0)
        self._hold = threading.Event()  # never set: a plain wait

    def start(self) -> float:
        """The run's start on its clock: the first tick is due now."""
        start = self.clock()
        self._next = start
        self._ration = _EarlyTicks(start)
        return start

    def until_due(self, stopping: Callable[[], bool]) -> tuple[float, bool]:
        """Wait for the next tick (or a wake within the ration, or ``stopping()``): (now, whether it is early)."""
        now = self.clock()
        if now < self._next and not stopping():
            self._wait(self.wake, max(0.0, self._next - now))
            self.wake.clear()
            now = self.clock()
            while now < self._next and not stopping():  # woken early: within the ration?
                wait_s = self._ration.wait_s(now)
                if wait_s <= 0:
                    break
                self._wait(self._hold, min(wait_s, self._next - now))
                now = self.clock()
        return now, now < self._next

    def ticked(self, now: float, early: bool) -> None:
        """A tick ran at ``now``: the one after it is due a period on (an early one moves nothing), never
        sooner than MIN_TICK_GAP_S."""
        self.tick_times.append(now)
        if early:
            self._ration.spend(now)
        else:
            self._next += self.period
            if self._next < now:  # fell behind: do not try to catch up
                self._next = now + self.period
        self._next = max(self._next, now + MIN_TICK_GAP_S)

    def pause(self) -> None:
        """A period's wait (or until woken): the pace of the stop action's ticks."""
        self._wait(self.wake, self.period)
        self.wake.clear()
