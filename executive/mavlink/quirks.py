"""What the link layer must know of an autopilot, by HEARTBEAT.autopilot (MAV_AUTOPILOT).

Each flavour (executive.autopilots) states its own and registers them here when it is registered: the link layer
sits below the flavours and never imports them. An autopilot nothing is registered for has no quirks.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LinkQuirks:
    """An autopilot's ways the link and the telemetry store allow for."""

    # Answers REQUEST_DATA_STREAM (ArduPilot's legacy stream groups): asked for where SET_MESSAGE_INTERVAL is not
    # enough.
    data_stream_groups: bool = False
    # Sends each MISSION_ITEM_REACHED several times (PX4: about 10, ~1 s apart): the last one of a mission just
    # replaced is not the new mission's.
    resends_reached: bool = False


NONE = LinkQuirks()
_BY_AUTOPILOT: dict[int, LinkQuirks] = {}


def register_link_quirks(mav_autopilot: int, quirks: LinkQuirks) -> None:
    _BY_AUTOPILOT[mav_autopilot] = quirks


def forget_link_quirks(mav_autopilot: int) -> None:
    _BY_AUTOPILOT.pop(mav_autopilot, None)


def link_quirks(mav_autopilot: int | None) -> LinkQuirks:
    """The quirks of the autopilot whose HEARTBEAT.autopilot is ``mav_autopilot`` (none for an unknown one)."""
    return _BY_AUTOPILOT.get(mav_autopilot, NONE) if mav_autopilot is not None else NONE
