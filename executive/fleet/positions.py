"""Where each vehicle is, as the separation watch and landings in turn see it: from its onboard API's telemetry,
or, for a silent vehicle, from its dead reckoning (executive.fleet.reckoning)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

# Adjacent layers are flown layer_m apart, each vehicle holding its own to within about a metre (ArduCopter SITL:
# 4.9-5.0 m between layers 5 m apart): two vehicles are on one level when closer vertically than layer_m less that.
ALTITUDE_HOLD_M = 1.0


def level_m(layer_m: float) -> float:
    """The vertical distance under which two vehicles count as on one level (a loss of separation when they are
    also within horizontal_m): ``layer_m`` less the altitude hold, never less than three quarters of it."""
    return layer_m - min(ALTITUDE_HOLD_M, layer_m / 4)


@dataclass(frozen=True)
class Position:
    """Where one vehicle is, from its API's telemetry."""

    name: str
    index: int
    lat: float
    lon: float
    alt_m: float  # above mean sea level where the autopilot gives it, else above its home
    airborne: bool
    home: tuple[float, float] | None = None  # where it lands: the autopilot's home (HOME_POSITION)
    # How far from here it may be: 0 where its API told it; a silent vehicle's dead reckoning's uncertainty
    # (executive.fleet.reckoning), which the separation watch and landings in turn keep the others away by too.
    spread_m: float = 0.0


def position_of(name: str, index: int, telemetry: dict[str, Any] | None) -> Position | None:
    if not telemetry or telemetry.get("lat_deg") is None or telemetry.get("lon_deg") is None:
        return None
    if telemetry["lat_deg"] == 0 and telemetry["lon_deg"] == 0:
        return None
    alt = telemetry.get("alt_msl_m")
    if alt is None:
        alt = telemetry.get("alt_rel_m") or 0.0
    airborne = bool(telemetry.get("armed")) and not telemetry.get("on_ground", False)
    home = None
    if telemetry.get("home_lat_deg") is not None and telemetry.get("home_lon_deg") is not None:
        home = (float(telemetry["home_lat_deg"]), float(telemetry["home_lon_deg"]))
    return Position(name, index, float(telemetry["lat_deg"]), float(telemetry["lon_deg"]), float(alt), airborne,
                    home)
