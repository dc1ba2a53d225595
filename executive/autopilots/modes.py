"""The modes the executive uses, by role, and each flavour's names for them (executive.autopilots.flavour)."""

from __future__ import annotations

import enum
from dataclasses import dataclass


class ModeRole(enum.StrEnum):
    """What the executive uses a mode for; a flavour's :class:`ModeRoles` names the mode for each."""

    ARM = "arm"  # the mode to arm in, under executive control, with position hold
    MISSION = "mission"
    RTL = "rtl"
    LAND = "land"
    PAUSE = "pause"  # hold where it is, whatever the sticks say (a mission paused from the onboard API)


@dataclass(frozen=True)
class ModeRoles:
    """The autopilot's names for the modes the executive uses."""

    arm: str
    mission: str
    rtl: str
    land: str
    pause: str
    # Modes the autopilot switches to by itself as the mission's final item runs (not an override).
    mission_end: tuple[str, ...] = ()
    # DO_SET_MODE's COMMAND_ACK is provisional for this long: a second ack in that time is the answer.
    second_ack_s: float = 0.0

    def __getitem__(self, role: ModeRole) -> str:
        """The mode for ``role`` (``roles[ModeRole.RTL]``)."""
        return {ModeRole.ARM: self.arm, ModeRole.MISSION: self.mission, ModeRole.RTL: self.rtl,
                ModeRole.LAND: self.land, ModeRole.PAUSE: self.pause}[ModeRole(role)]
