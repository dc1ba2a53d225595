"""What to write so that the autopilot enforces a mission's Geofence itself, and how to tell whether its fence is
on: each flavour's own parameters (executive.autopilots.ardupilot, .px4), asked with the mission's fence."""

from __future__ import annotations

from executive.autopilots.flavour import FenceSwitch, Flavour
from executive.autopilots.identity import Autopilot
from executive.autopilots.registry import flavour_for
from executive.mission.fence import Geofence

__all__ = ["FenceSwitch", "fence_parameters", "fence_switch"]


def fence_parameters(autopilot: Autopilot | Flavour | None, fence: Geofence) -> list[tuple[str, float]]:
    """(name, value) to write, in order, for ``autopilot`` to enforce ``fence`` (empty: it has no such parameters)."""
    return flavour_for(autopilot).fence_parameters(fence.max_altitude_m, fence.max_distance_m, bool(fence.shapes),
                                                   fence.action.value)


def fence_switch(autopilot: Autopilot | Flavour | None) -> FenceSwitch | None:
    return flavour_for(autopilot).fence_switch
