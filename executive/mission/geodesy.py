"""Distances between places on Earth, where a sphere is close enough (checks, telemetry readouts, fences).

Route planning measures on the WGS84 ellipsoid instead (pyproj, in route.solver).
"""

from __future__ import annotations

import math


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Great-circle distance on a spherical Earth (haversine)."""
    r = 6371008.8
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dp = p2 - p1
    dl = math.radians(lon2 - lon1)
    a = math.sin(dp / 2) ** 2 + math.cos(p1) * math.cos(p2) * math.sin(dl / 2) ** 2
    return 2 * r * math.asin(min(1.0, math.sqrt(a)))


SWAP_HINT_FROM_M = 100_000.0  # a point this far off is worth a second look


def swapped_hint(lat: float, lon: float, ref_lat: float, ref_lon: float) -> str:
    """", latitude and longitude swapped? ..." when (lat, lon) is far from the reference and (lon, lat) is near it;
    else "". A CSV with its columns the other way round, or a GeoJSON position written as [lat, lon]."""
    far = distance_m(ref_lat, ref_lon, lat, lon)
    if far < SWAP_HINT_FROM_M or abs(lon) > 90.0:
        return ""
    near = distance_m(ref_lat, ref_lon, lon, lat)
    if near > min(far / 100.0, SWAP_HINT_FROM_M):
        return ""
    return f"; latitude and longitude swapped? as {lon:.7f}, {lat:.7f} it would be {near:.0f} m away"
