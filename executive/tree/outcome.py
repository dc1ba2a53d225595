"""How a run ended: its outcome and its exit code (the result and its summary: executive.tree.run_result).

Exit codes: 0 the mission completed; 1 aborted (an emergency branch or a failing stage ended it, or a stop
signal); 2 bad input; 3 no link; 4 the mission on board was replaced from another ground station (the
executive handed off and watched the landing: a restart must not fly its mission again).
"""

from __future__ import annotations

import enum

from executive.mission.types import EndAction

EXIT_COMPLETED, EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_NO_LINK, EXIT_MISSION_REPLACED = 0, 1, 2, 3, 4


class Outcome(enum.StrEnum):
    """How a run ended, as the summary's ``result`` says it; each carries its exit code."""

    COMPLETED = "completed"
    ABORTED = "aborted"  # an emergency branch or a failing stage ended it, or a stop signal
    NO_LINK = "no_link"  # no autopilot at the start, or the link lost past link_lost_exit_s
    MISSION_REPLACED = "mission_replaced"  # another ground station's mission flies: the executive handed off

    @property
    def exit_code(self) -> int:
        return {Outcome.COMPLETED: EXIT_COMPLETED, Outcome.ABORTED: EXIT_ABORTED, Outcome.NO_LINK: EXIT_NO_LINK,
                Outcome.MISSION_REPLACED: EXIT_MISSION_REPLACED}[self]


class StopAction(enum.StrEnum):
    """What SIGINT/SIGTERM does to a vehicle in the air (a mission's ``on_stop``)."""

    CONTINUE = "continue"  # nothing commanded: the autopilot flies on with the uploaded mission
    RTL = EndAction.RTL.value
    LAND = EndAction.LAND.value
