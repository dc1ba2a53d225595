"""The fakes (executive.tree.testing, shipped for plugin authors), and what only this project's tests use."""

from __future__ import annotations

from typing import Any

from executive.tree.testing import *  # noqa: F403
from executive.tree.testing import Board
from executive.tree.testing import __all__ as _shipped

__all__ = list(_shipped) + ["SQUARE", "put_fenced_mission"]

# A field near the fakes' home, as a fence zone.
SQUARE = ((-30.0700, -51.1220), (-30.0750, -51.1220), (-30.0750, -51.1150), (-30.0700, -51.1150))


def put_fenced_mission(board: Board, fence: Any, mode: Any = "enable") -> None:
    """The runner's ``mission`` with ``fence`` (a Geofence) and ``autopilot_fence`` ``mode``, and no PoIs."""
    from executive.mission.fence import AutopilotFence
    from executive.mission.pois import PoiSource
    from executive.tree.blackboard import MissionContext
    board.put("mission", MissionContext("m", PoiSource(inline=()), geofence=fence,
                                        autopilot_fence=AutopilotFence(mode)))
