"""How many mission items an autopilot stores: past it, MISSION_COUNT is answered with MAV_MISSION_NO_SPACE.

Measured by sending MISSION_COUNT and reading the answer (a MISSION_REQUEST, or the NO_SPACE ack):
ArduCopter 4.1 SITL stores 650 items, home (seq 0) included, and refuses 651; PX4 1.17 SITL stores
10000 and refuses 10001. A board's own storage differs (ArduPilot keeps a mission in its FRAM or
EEPROM, and on the SD card with BRD_SD_MISSION), so a count past these is said before anything is sent,
not refused: the autopilot's answer decides.
"""

from __future__ import annotations

from executive.autopilots.identity import Autopilot

MISSION_CAPACITY = {Autopilot.ARDUPILOT: 650, Autopilot.PX4: 10000}
MEASURED_ON = {Autopilot.ARDUPILOT: "ArduCopter 4.1 SITL", Autopilot.PX4: "PX4 1.17 SITL"}
MISSION_COUNT_MAX = 65535  # MISSION_COUNT.count is a uint16


def capacity_note(items: int, autopilot: Autopilot | None) -> str | None:
    """What to say of a mission of ``items`` items (home included) for ``autopilot``, or None when it fits.

    For ANY (or an unknown autopilot) it is held to the smallest storage known."""
    known = [autopilot] if autopilot in MISSION_CAPACITY else list(MISSION_CAPACITY)
    flavour = min(known, key=lambda a: MISSION_CAPACITY[a])
    capacity = MISSION_CAPACITY[flavour]
    if items <= capacity:
        return None
    return (f"{items} mission items: more than {MEASURED_ON[flavour]} stores ({capacity}); an autopilot with no "
            f"room answers MISSION_COUNT with NO_SPACE (a board may store more, ArduPilot's with BRD_SD_MISSION)")
