"""How many mission items an autopilot stores: past it, MISSION_COUNT is answered with MAV_MISSION_NO_SPACE.

Each flavour says its own (Flavour.mission_capacity), measured by sending MISSION_COUNT and reading the answer
(a MISSION_REQUEST, or the NO_SPACE ack). A board's own storage differs (ArduPilot keeps a mission in its FRAM
or EEPROM, and on the SD card with BRD_SD_MISSION), so a count past these is said before anything is sent, not
refused: the autopilot's answer decides.
"""

from __future__ import annotations

from executive.autopilots.flavour import Flavour
from executive.autopilots.identity import Autopilot
from executive.autopilots.registry import flavour_for, flavours

MISSION_COUNT_MAX = 65535  # MISSION_COUNT.count is a uint16


def capacity_note(items: int, autopilot: Autopilot | Flavour | None) -> str | None:
    """What to say of a mission of ``items`` items (home included) for ``autopilot``, or None when it fits.

    For ANY (or an autopilot without a known capacity) it is held to the smallest storage known."""
    own = flavour_for(autopilot)
    known = [own] if own.mission_capacity is not None else [f for f in flavours() if f.mission_capacity is not None]
    if not known:
        return None
    flavour = min(known, key=lambda f: f.mission_capacity or 0)
    capacity = flavour.mission_capacity or 0
    if items <= capacity:
        return None
    return (f"{items} mission items: more than {flavour.measured_on} stores ({capacity}); an autopilot with no "
            f"room answers MISSION_COUNT with NO_SPACE (a board may store more, ArduPilot's with BRD_SD_MISSION)")
