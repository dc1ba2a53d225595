"""The live terminal view (``bt-exec MISSION --watch``): the tree with statuses and a status line.

Redrawn only when what it shows changes (altitude to the metre, battery to the
per cent), and at most a few times a second; never when stdout is not a
terminal. It fits the terminal (80x24 at least): a branch that is not running
is one line, every line is cut to the width, and the status line wraps.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from typing import Any, TextIO

import py_trees

from executive.mavlink.snapshot import Snapshot
from executive.schema.ports import Output

CLEAR = "\x1b[H\x1b[2J"
MIN_REDRAW_S = 0.25
BAR = 20
DEFAULT_SIZE = (80, 24)  # columns, lines: a terminal that does not say its size
MARK = {py_trees.common.Status.RUNNING: "*", py_trees.common.Status.SUCCESS: "✓",
        py_trees.common.Status.FAILURE: "✕", py_trees.common.Status.INVALID: "-"}


def progress_bar(done: int, total: int, width: int = BAR) -> str:
    filled = 0 if total <= 0 else round(width * min(done, total) / total)
    return "[" + "#" * filled + "-" * (width - filled) + f"] {done}/{total}"


def status_line(t: Snapshot, values: dict[str, Any]) -> str:
    """Mode, armed, battery, altitude, PoIs, the upload under way, the emergency in charge."""
    return " | ".join(status_parts(t, values))


def status_parts(t: Snapshot, values: dict[str, Any]) -> list[str]:
    parts = [f"mode {t.mode or '?'}", "ARMED" if t.armed else "disarmed",
             f"battery {t.battery_remaining_pct:.0f} %" if t.battery_remaining_pct is not None else "battery ?",
             f"alt {t.alt_rel_m:.0f} m" if t.alt_rel_m is not None else "alt ?",
             "link OK" if t.link_ok else "LINK LOST"]
    progress = values.get(Output.PROGRESS)
    if progress is not None:
        parts.append(f"PoIs {progress.pois_reached}/{progress.pois_total}")
    transfer = values.get(Output.TRANSFER_PROGRESS)
    if transfer is not None and transfer[0] < transfer[1]:
        parts.append("upload " + progress_bar(*transfer))
    emergency = values.get("emergency") or ()
    if emergency:
        parts.append("EMERGENCY " + ", ".join(emergency))
    return parts


def terminal_size(stream: TextIO) -> tuple[int, int]:
    """(columns, lines) of the terminal ``stream`` writes to, or 80x24 where it does not say."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (OSError, ValueError, AttributeError):
        return DEFAULT_SIZE
    return (size.columns or DEFAULT_SIZE[0], size.lines or DEFAULT_SIZE[1])


def _cut(line: str, width: int) -> str:
    return line if len(line) <= width else line[:width - 1] + "…"


def _active(node: py_trees.behaviour.Behaviour) -> bool:
    return node.status == py_trees.common.Status.RUNNING


def tree_lines(root: py_trees.behaviour.Behaviour, width: int, height: int) -> list[str]:
    """The tree in at most ``height`` lines of at most ``width`` characters: the branches running are open, each
    other composite is one line saying how many nodes it holds; where that is still too many, the lines of the
    nodes running (and their parents) are kept first."""
    rows: list[tuple[str, bool]] = []  # (line, on the path of a node running)

    def walk(node: py_trees.behaviour.Behaviour, depth: int) -> None:
        children = list(node.children)
        open_ = not children or depth == 0 or _active(node)
        below = "" if open_ else f"  (+{sum(1 for _ in node.iterate()) - 1})"
        feedback = f": {node.feedback_message}" if node.feedback_message and not children else ""
        rows.append((_cut(f"{'  ' * depth}{MARK[node.status]} {node.name}{below}{feedback}", width),
                     depth == 0 or _active(node)))
        if open_:
            for child in children:
                walk(child, depth + 1)

    walk(root, 0)
    if len(rows) <= height:
        return [line for line, _ in rows]
    kept = [line for line, active in rows if active][:height - 1]
    return kept + [f"… {len(rows) - len(kept)} more nodes (a bigger terminal shows them)"[:width]]


def wrapped(parts: list[str], width: int, joiner: str = " | ") -> list[str]:
    """``parts`` joined on as few lines of at most ``width`` as they fit (a part longer than that is cut)."""
    lines: list[str] = []
    for part in parts:
        if lines and len(lines[-1]) + len(joiner) + len(part) <= width:
            lines[-1] += joiner + part
        else:
            lines.append(_cut(part, width))
    return lines


class LiveView:
    """Draws on ``stream`` (a terminal) after a tick that changed what it shows, within the terminal's size
    (``size``: its columns and lines, asked at each redraw so that a resized terminal is followed)."""

    def __init__(self, stream: TextIO, clock: Callable[[], float] = time.monotonic,
                 size: Callable[[], tuple[int, int]] | None = None) -> None:
        self._stream = stream
        self._clock = clock
        self._size = size or (lambda: terminal_size(stream))
        self._last = ""
        self._last_at = -1e9
        self.redraws = 0

    @classmethod
    def for_terminal(cls, stream: TextIO) -> LiveView | None:
        """A view on ``stream`` if it is a terminal; None otherwise (a pipe, a file, the journal)."""
        return cls(stream) if stream.isatty() else None

    def update(self, root: py_trees.behaviour.Behaviour, t: Snapshot, values: dict[str, Any]) -> bool:
        columns, lines = self._size()
        width = max(columns - 1, 20)  # the last column left free: some terminals wrap a line that fills it
        status = wrapped(status_parts(t, values), width)
        # One line fewer than the terminal's: the newline after the last would scroll the view by one.
        tree = tree_lines(root, width, max(lines - 1 - len(status), 3))
        text = "\n".join(tree + status) + "\n"
        now = self._clock()
        if text == self._last or (now - self._last_at < MIN_REDRAW_S and self._last):
            return False
        self._stream.write(CLEAR + text)
        self._stream.flush()
        self._last, self._last_at = text, now
        self.redraws += 1
        return True
