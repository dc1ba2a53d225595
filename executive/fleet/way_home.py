"""Whether a vehicle is on its way home, from what its API says it is doing.

Every PoI of its reached is not enough: a PoI counts reached at its MISSION_ITEM_REACHED, which the simulator sends
on arrival where the waypoint holds (executive.sim.mission_runner: before the hold), so a vehicle holding at its last
PoI has no PoI left and is still there, over that PoI, not on its way home (seen: a take-off waited out its whole
limit for a neighbour holding at its last PoI, counted "about to land"). It is on its way home once its mission has
moved past its last PoI's item (MISSION_CURRENT beyond that waypoint's seq: the RTL item, a detour around a fence
zone on the way back), or its autopilot flies a return or a landing of its own; where the API says neither, once
it has left its last PoI.
"""

from __future__ import annotations

from typing import Any

from executive.fleet.vehicles import VehicleTrack
from executive.mission.geodesy import distance_m

# The autopilot's own returns and landings (ArduCopter's mode names; PX4's as the executive names them).
RETURN_MODES = ("RTL", "SMART_RTL", "LAND", "AUTO.RTL", "AUTO.LAND")
AT_POI_M = 10.0  # within this of its last PoI it is still there (ArduCopter's WPNAV_RADIUS is 2 m; a hold drifts)


def no_poi_left(v: VehicleTrack) -> bool:
    """Its mission has no PoI of its own left to reach (every one reached, or it has none)."""
    progress = (v.state or {}).get("progress") or {}
    return progress.get("pois_total") is not None and progress.get("next") is None


def heading_home(v: VehicleTrack) -> bool:
    """On its way home: no PoI left, and no longer at its last one (see the module's docstring)."""
    if not no_poi_left(v):
        return False
    state: dict[str, Any] = v.state or {}
    telemetry = state.get("telemetry") or {}
    if telemetry.get("mode") in RETURN_MODES:
        return True
    pois = [p for p in (state.get("plan") or {}).get("pois") or () if p.get("seq") is not None]
    if not pois:
        return True  # nothing to say it is anywhere but on its way
    last = max(pois, key=lambda p: int(p["seq"]))
    current = telemetry.get("mission_current_seq")
    if current is None:
        current = (state.get("progress") or {}).get("current_seq")
    if current is not None:
        return int(current) > int(last["seq"])
    if telemetry.get("lat_deg") is None or telemetry.get("lon_deg") is None:
        return True
    return distance_m(float(telemetry["lat_deg"]), float(telemetry["lon_deg"]), float(last["lat"]),
                      float(last["lon"])) > AT_POI_M
