"""Each autopilot's fence parameters: what to write so that it enforces a mission's Geofence itself, and how to
tell whether its fence is on.

ArduPilot (AC_Fence): FENCE_ENABLE, FENCE_TYPE (bits: 1 maximum altitude, 2 circle around home, 4 the polygons
and circles uploaded with mission_type FENCE), FENCE_ACTION, FENCE_ALT_MAX, FENCE_RADIUS. PX4 (Geofence):
GF_ACTION, GF_MAX_HOR_DIST and GF_MAX_VER_DIST (0: off); its uploaded polygons and circles are checked whenever
GF_ACTION is not 0, so it has no enable of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

from executive.autopilots.identity import Autopilot
from executive.mission.fence import FenceAction, Geofence

AP_FENCE_ALT_MAX, AP_FENCE_CIRCLE, AP_FENCE_POLYGON = 1, 2, 4
AP_ACTION = {FenceAction.REPORT: 0, FenceAction.RTL: 1, FenceAction.LAND: 2, FenceAction.HOLD: 4}  # 4: brake
PX4_ACTION = {FenceAction.REPORT: 1, FenceAction.HOLD: 2, FenceAction.RTL: 3, FenceAction.LAND: 5}


@dataclass(frozen=True)
class FenceSwitch:
    """The parameter that says whether the autopilot enforces its fence, and the values that mean "off"."""

    name: str
    off: tuple[float, ...]


def fence_parameters(autopilot: Autopilot | None, fence: Geofence) -> list[tuple[str, float]]:
    """(name, value) to write, in order, for ``autopilot`` to enforce ``fence`` (empty: it has no such parameters)."""
    if autopilot is Autopilot.ARDUPILOT:
        kinds = ((AP_FENCE_ALT_MAX if fence.max_altitude_m else 0) | (AP_FENCE_CIRCLE if fence.max_distance_m else 0)
                 | (AP_FENCE_POLYGON if fence.shapes else 0))
        out = [("FENCE_TYPE", float(kinds)), ("FENCE_ACTION", float(AP_ACTION[fence.action]))]
        if fence.max_altitude_m:
            out.append(("FENCE_ALT_MAX", fence.max_altitude_m))
        if fence.max_distance_m:
            out.append(("FENCE_RADIUS", fence.max_distance_m))
        return out + [("FENCE_ENABLE", 1.0)]  # last: enabled only once it says what to enforce
    if autopilot is Autopilot.PX4:
        return [("GF_MAX_HOR_DIST", fence.max_distance_m), ("GF_MAX_VER_DIST", fence.max_altitude_m),
                ("GF_ACTION", float(PX4_ACTION[fence.action]))]
    return []


def fence_switch(autopilot: Autopilot | None) -> FenceSwitch | None:
    if autopilot is Autopilot.ARDUPILOT:
        return FenceSwitch("FENCE_ENABLE", (0.0,))
    if autopilot is Autopilot.PX4:
        return FenceSwitch("GF_ACTION", (0.0,))
    return None
