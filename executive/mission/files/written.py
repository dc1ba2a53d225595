"""What a format's writer is given: the mission as a file keeps it. Only writing imports it (``-o FILE``, the
exports), so reading a file builds no dataclass for it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from executive.mission.fence import FenceShape
from executive.mission.files.document import SourceItem


@dataclass(frozen=True)
class Written:
    """What is written to a file: the mission's items (home apart), the fence and rally points, each item's role
    (for a drawing of the flight) and the file's name without its suffix."""

    items: Sequence[SourceItem]
    home: SourceItem | None
    autopilot: str | None = None
    fence: tuple[FenceShape, ...] = ()
    rally: tuple[SourceItem, ...] = ()
    roles: Sequence[str] | None = None
    name: str = ""
