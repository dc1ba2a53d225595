"""Who holds a paused vehicle, and until when: each holder's pause ends at its own resume or when its lease runs
out, and the vehicle goes on only when the last one has ended.

A pause names its holder (the API's ``holder``; ``operator`` where it names none). The fleet's coordinator holds as
``fleet``: its resume, once two vehicles are clear of each other, ends its own hold and leaves an operator's pause in
place. A resume with ``all`` ends every hold.
"""

from __future__ import annotations

import math

OPERATOR = "operator"  # the holder of a pause that names none (bt-exec pause, a ground station's script)
FLEET = "fleet"  # the fleet's coordinator (its separation watch, landings in turn)
LAPSED = "(lease ran out)"  # ours: a resume after a lease that did not show yet, tried again


class PauseHolds:
    """Each holder's end, on the leaf's clock: ``math.inf`` for a pause without a lease."""

    def __init__(self) -> None:
        self._until: dict[str, float] = {}

    def take(self, holder: str, now: float, for_s: float | None) -> None:
        """A pause taken (or renewed) by ``holder``: a lease never shortens what that holder already holds."""
        until = math.inf if for_s is None else now + for_s
        self._until[holder] = max(until, self._until.get(holder, -math.inf))

    def release(self, holder: str) -> list[str]:
        """``holder``'s hold ended (by its resume); the holders left, in order."""
        self._until.pop(holder, None)
        self._until.pop(LAPSED, None)
        return self.holders

    def clear(self) -> None:
        self._until.clear()

    def lapsed(self, now: float) -> bool:
        """The leases that ran out by ``now`` dropped: True where that left no hold (the vehicle goes on)."""
        ended = [h for h, until in self._until.items() if until <= now]
        for h in ended:
            del self._until[h]
        return bool(ended) and not self._until

    @property
    def holders(self) -> list[str]:
        return sorted(h for h in self._until if h != LAPSED)

    def describe(self, now: float) -> str:
        """The holds left, for a person: ``operator (until resumed), fleet (8 s left)``."""
        return ", ".join(h + (" (until resumed)" if self._until[h] == math.inf else
                              f" ({max(0.0, self._until[h] - now):.0f} s left)") for h in self.holders)

    def __bool__(self) -> bool:
        return bool(self._until)
