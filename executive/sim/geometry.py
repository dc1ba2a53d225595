"""Flat-Earth metres around a point: all a simulated mission needs."""

from __future__ import annotations

import math

EARTH_R = 6378137.0

# ArduCopter custom_mode numbers.


def offset(lat: float, lon: float, north_m: float, east_m: float) -> tuple[float, float]:
    return (lat + math.degrees(north_m / EARTH_R),
            lon + math.degrees(east_m / (EARTH_R * math.cos(math.radians(lat)))))


def ne_to(lat1: float, lon1: float, lat2: float, lon2: float) -> tuple[float, float]:
    """North/east metres from point 1 to point 2 (flat Earth, fine for a mission)."""
    north = math.radians(lat2 - lat1) * EARTH_R
    east = math.radians(lon2 - lon1) * EARTH_R * math.cos(math.radians(lat1))
    return north, east
