"""Whether a vehicle is on its way home, from what its API says it is doing."""

from __future__ import annotations

from executive.fleet.vehicles import VehicleTrack


def heading_home(v: VehicleTrack) -> bool:
    """Its mission has no PoI of its left (every one reached)."""
    progress = (v.state or {}).get("progress") or {}
    return progress.get("pois_total") is not None and progress.get("next") is None
