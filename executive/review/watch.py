"""The live terminal view (``bt-exec MISSION --watch``): the tree with statuses and a status line.

Redrawn only when what it shows changes (altitude to the metre, battery to the
per cent), and at most a few times a second; never when stdout is not a
terminal. The tree is py_trees' own unicode tree with statuses.
"""

from __future__ import annotations

import time
from typing import Any, Callable, TextIO

import py_trees

from executive.mavlink.snapshot import Snapshot

CLEAR = "\x1b[H\x1b[2J"
MIN_REDRAW_S = 0.25
BAR = 20


def progress_bar(done: int, total: int, width: int = BAR) -> str:
    filled = 0 if total <= 0 else round(width * min(done, total) / total)
    return "[" + "#" * filled + "-" * (width - filled) + f"] {done}/{total}"


def status_line(t: Snapshot, values: dict[str, Any]) -> str:
    """Mode, armed, battery, altitude, PoIs, the upload under way, the emergency in charge."""
    parts = [f"mode {t.mode or '?'}", "ARMED" if t.armed else "disarmed",
             f"battery {t.battery_remaining_pct:.0f} %" if t.battery_remaining_pct is not None else "battery ?",
             f"alt {t.alt_rel_m:.0f} m" if t.alt_rel_m is not None else "alt ?",
             "link OK" if t.link_ok else "LINK LOST"]
    progress = values.get("progress")
    if progress is not None:
        parts.append(f"PoIs {progress.pois_reached}/{progress.pois_total}")
    transfer = values.get("transfer_progress")
    if transfer is not None and transfer[0] < transfer[1]:
        parts.append("upload " + progress_bar(*transfer))
    emergency = values.get("emergency") or ()
    if emergency:
        parts.append("EMERGENCY " + ", ".join(emergency))
    return " | ".join(parts)


class LiveView:
    """Draws on ``stream`` (a terminal) after a tick that changed what it shows."""

    def __init__(self, stream: TextIO, clock: Callable[[], float] = time.monotonic) -> None:
        self._stream = stream
        self._clock = clock
        self._last = ""
        self._last_at = -1e9
        self.redraws = 0

    @classmethod
    def for_terminal(cls, stream: TextIO) -> "LiveView | None":
        """A view on ``stream`` if it is a terminal; None otherwise (a pipe, a file, the journal)."""
        return cls(stream) if stream.isatty() else None

    def update(self, root: py_trees.behaviour.Behaviour, t: Snapshot, values: dict[str, Any]) -> bool:
        text = py_trees.display.unicode_tree(root, show_status=True) + "\n" + status_line(t, values) + "\n"
        now = self._clock()
        if text == self._last or now - self._last_at < MIN_REDRAW_S and self._last:
            return False
        self._stream.write(CLEAR + text)
        self._stream.flush()
        self._last, self._last_at = text, now
        self.redraws += 1
        return True
