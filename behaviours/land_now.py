"""LandNow: the emergency LAND where the vehicle is."""

from behaviours.emergency_action import ModeAction
from executive.autopilots.modes import ModeRole
from executive.tree.registry import LeafRole


class LandNow(ModeAction):
    """Emergency landing where the vehicle is: switches to LAND and holds
    until landed and disarmed. Replaces an RTL under way. Nothing is
    commanded on the ground.

    Reads ``telemetry``. Writes nothing. Acts through the vehicle interface.

    RUNNING: descending. SUCCESS: on the ground and disarmed. FAILURE: ``timeout_s``.
    """

    mode_role = ModeRole.LAND
    roles = (LeafRole.STOP_LAND,)
