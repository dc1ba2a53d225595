"""ReturnToLaunch: the emergency RTL."""

from behaviours.emergency_action import ModeAction
from executive.autopilots.modes import ModeRole
from executive.tree.registry import LeafRole


class ReturnToLaunch(ModeAction):
    """Emergency return: switches to RTL (ArduPilot and PX4) and holds until
    landed and disarmed at home. Nothing is commanded on the ground.

    Reads ``telemetry``. Writes nothing. Acts through the vehicle interface.

    RUNNING: returning. SUCCESS: on the ground and disarmed. FAILURE: ``timeout_s``.
    """

    mode_role = ModeRole.RTL
    roles = (LeafRole.STOP_RTL,)
