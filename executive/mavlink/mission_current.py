"""MISSION_SET_CURRENT: send the vehicle on to another item of its mission (after a mission changed in flight).

ArduPilot 4.1 and PX4 both take the message; MAV_CMD_DO_SET_MISSION_CURRENT, which has a COMMAND_ACK, came later
and ArduPilot 4.1 does not know it. The message has no ack: MISSION_CURRENT shows whether it was taken.
"""

from __future__ import annotations

from executive.mavlink.endpoint import Endpoint


def send_set_current(link: Endpoint, seq: int) -> bool:
    """MISSION_SET_CURRENT to the autopilot for item ``seq``; False before an autopilot was found."""
    if link.target_system is None:
        return False
    link.send(link.mav.mission_set_current_encode(link.target_system, link.target_component or 0, seq))
    return True
