"""What the link layer must know of an autopilot, by HEARTBEAT.autopilot (MAV_AUTOPILOT).

The link layer sits below the flavours (executive.autopilots) and never imports them, yet works without them (a
link on its own, as the bench uses one): the built-in flavours' quirks are stated here, and each flavour holds
its autopilot's. A new flavour's are registered with it. An autopilot nothing is registered for has no quirks.
The link knows the autopilot, not the vehicle class: every flavour of one autopilot has the same.
"""

from __future__ import annotations

from typing import NamedTuple

from pymavlink.dialects.v20 import ardupilotmega as mavlink


class LinkQuirks(NamedTuple):  # a named tuple: one compiled method at import, where a frozen dataclass has six
    """An autopilot's ways the link and the telemetry store allow for."""

    # Answers REQUEST_DATA_STREAM (ArduPilot's legacy stream groups): asked for where SET_MESSAGE_INTERVAL is not
    # enough.
    data_stream_groups: bool = False
    # Sends each MISSION_ITEM_REACHED several times (PX4: about 10, ~1 s apart): the last one of a mission just
    # replaced is not the new mission's.
    resends_reached: bool = False


NONE = LinkQuirks()
ARDUPILOT = LinkQuirks(data_stream_groups=True)
PX4 = LinkQuirks(resends_reached=True)  # about 10 times, ~1 s apart (../shared/px4-sitl/README.md)
_BUILT_IN = {mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: ARDUPILOT, mavlink.MAV_AUTOPILOT_PX4: PX4}
_BY_AUTOPILOT: dict[int, LinkQuirks] = dict(_BUILT_IN)


def register_link_quirks(mav_autopilot: int, quirks: LinkQuirks) -> None:
    """The quirks of the autopilot whose HEARTBEAT.autopilot is ``mav_autopilot``; a second, different set for
    the same autopilot is a ValueError."""
    known = _BY_AUTOPILOT.get(mav_autopilot)
    if known is not None and known != quirks:
        raise ValueError(f"MAV_AUTOPILOT {mav_autopilot} has other link quirks already: {known}")
    _BY_AUTOPILOT[mav_autopilot] = quirks


def forget_link_quirks(mav_autopilot: int) -> None:
    """Back to what the link knows without the flavours (a test's flavour unregistered)."""
    if mav_autopilot in _BUILT_IN:
        _BY_AUTOPILOT[mav_autopilot] = _BUILT_IN[mav_autopilot]
    else:
        _BY_AUTOPILOT.pop(mav_autopilot, None)


def link_quirks(mav_autopilot: int | None) -> LinkQuirks:
    """The quirks of the autopilot whose HEARTBEAT.autopilot is ``mav_autopilot`` (none for an unknown one)."""
    return _BY_AUTOPILOT.get(mav_autopilot, NONE) if mav_autopilot is not None else NONE
