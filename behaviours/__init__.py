"""The leaves, and the registry that makes them known to the loader under their class names."""

from behaviours.arm import Arm
from behaviours.battery import BatteryCritical, BatteryLow
from behaviours.build_mission import BuildMission
from behaviours.change_mission import ChangeMission
from behaviours.change_on_ground import ChangeOnGround
from behaviours.disarm import Disarm
from behaviours.enable_fence import EnableFence
from behaviours.end_mission import EndMission
from behaviours.geofence import GeofenceBreach
from behaviours.land_now import LandNow
from behaviours.link_lost import LinkLost
from behaviours.link_resync import LinkResync
from behaviours.mission_replaced import MissionReplaced
from behaviours.monitor_mission import MonitorMission
from behaviours.pilot_override import PilotOverride
from behaviours.plan_route import PlanRoute
from behaviours.read_pois import ReadPOIs
from behaviours.return_to_launch import ReturnToLaunch
from behaviours.start_mission import StartMission
from behaviours.upload_fence import UploadFence
from behaviours.upload_mission import UploadMission
from behaviours.wait_for_start import WaitForStart
from behaviours.wait_landed import WaitLanded
from behaviours.wait_standby import WaitStandby
from executive.tree.registry import LeafRegistry

LEAVES = (
    WaitStandby, ReadPOIs, PlanRoute, BuildMission, UploadMission, UploadFence, EnableFence, Arm, StartMission,
    MonitorMission, ChangeMission, ChangeOnGround,
    EndMission, WaitLanded, Disarm, BatteryCritical, BatteryLow, GeofenceBreach, PilotOverride, MissionReplaced,
    LinkLost, LinkResync, ReturnToLaunch, LandNow, WaitForStart,
)


def leaf_registry() -> LeafRegistry:
    """Every leaf of this package, registered under its class name."""
    registry = LeafRegistry()
    for cls in LEAVES:
        registry.register(cls)
    return registry


__all__ = [cls.__name__ for cls in LEAVES] + ["LEAVES", "leaf_registry"]
