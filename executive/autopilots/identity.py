"""Which autopilot the executive talks to, told from HEARTBEAT.autopilot (MAV_AUTOPILOT)."""

from __future__ import annotations

import enum

from pymavlink.dialects.v20 import ardupilotmega as mavlink


class Autopilot(str, enum.Enum):
    """An autopilot flavour; ``ANY`` is what a mission says when it flies on whichever is found."""

    ARDUPILOT = "ardupilot"
    PX4 = "px4"
    OTHER = "other"  # a MAV_AUTOPILOT the executive has no table for: it is held to the strictest
    ANY = "any"

    def __str__(self) -> str:
        return self.value

    @classmethod
    def of(cls, mav_autopilot: int | None) -> "Autopilot | None":
        """The flavour of a HEARTBEAT's ``autopilot`` field (None: no HEARTBEAT yet)."""
        if mav_autopilot is None:
            return None
        return {mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: cls.ARDUPILOT,
                mavlink.MAV_AUTOPILOT_PX4: cls.PX4}.get(mav_autopilot, cls.OTHER)

    def accepts(self, found: "Autopilot | None") -> bool:
        """A mission for ``self`` may fly on ``found``."""
        return self is Autopilot.ANY or found is self

    def to_build_for(self) -> "Autopilot":
        """The flavour to build for without a vehicle: a mission for any autopilot is built (and its notes
        said) for the one that keeps least of it, ArduPilot."""
        return Autopilot.PX4 if self is Autopilot.PX4 else Autopilot.ARDUPILOT
