"""The separation watch: every pair of airborne vehicles closer than ``horizontal_m`` horizontally with less than
``layer_m`` between them vertically; the one of lower priority (the higher index in the fleet file) is held
until they are clear again."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, Sequence

from executive.mission.geodesy import distance_m

CLEAR_MARGIN = 1.2  # clear again beyond this many horizontal_m (or layer_m vertically): no pause/resume chatter


@dataclass(frozen=True)
class Position:
    """Where one vehicle is, from its API's telemetry."""

    name: str
    index: int
    lat: float
    lon: float
    alt_m: float  # above mean sea level where the autopilot gives it, else above its home
    airborne: bool


def position_of(name: str, index: int, telemetry: dict[str, Any] | None) -> Position | None:
    if not telemetry or telemetry.get("lat_deg") is None or telemetry.get("lon_deg") is None:
        return None
    if telemetry["lat_deg"] == 0 and telemetry["lon_deg"] == 0:
        return None
    alt = telemetry.get("alt_msl_m")
    if alt is None:
        alt = telemetry.get("alt_rel_m") or 0.0
    airborne = bool(telemetry.get("armed")) and not telemetry.get("on_ground", False)
    return Position(name, index, float(telemetry["lat_deg"]), float(telemetry["lon_deg"]), float(alt), airborne)


@dataclass(frozen=True)
class Pair:
    first: Position  # the higher priority (lower index)
    second: Position
    horizontal_m: float
    vertical_m: float


def pairs(positions: Sequence[Position]) -> list[Pair]:
    """Every pair of airborne vehicles, the higher-priority one first."""
    flying = sorted((p for p in positions if p.airborne), key=lambda p: p.index)
    return [Pair(a, b, distance_m(a.lat, a.lon, b.lat, b.lon), abs(a.alt_m - b.alt_m))
            for a, b in itertools.combinations(flying, 2)]


@dataclass
class SeparationWatch:
    """Which vehicles to hold and which to let go, tick by tick; the closest approach and the pauses, counted."""

    horizontal_m: float
    layer_m: float
    held: dict[str, str] = field(default_factory=dict)  # held vehicle -> the vehicle it gives way to
    pauses: int = 0
    min_horizontal_m: float | None = None  # the closest two airborne vehicles came horizontally
    min_at: dict[str, Any] | None = None  # ... which two, and the vertical between them then

    def conflict(self, pair: Pair) -> bool:
        return pair.horizontal_m < self.horizontal_m and pair.vertical_m < self.layer_m

    def clear(self, pair: Pair | None) -> bool:
        return pair is None or pair.horizontal_m > self.horizontal_m * CLEAR_MARGIN \
            or pair.vertical_m >= self.layer_m * CLEAR_MARGIN

    def step(self, positions: Sequence[Position], may_hold: set[str]) -> tuple[list[Pair], list[str]]:
        """This tick's (pairs to hold the second of, vehicles to let go). ``may_hold``: the vehicles the
        coordinator may pause (flying their mission; not one an emergency has taken)."""
        found = pairs(positions)
        for p in found:
            if self.min_horizontal_m is None or p.horizontal_m < self.min_horizontal_m:
                self.min_horizontal_m = p.horizontal_m
                self.min_at = {"vehicles": [p.first.name, p.second.name], "horizontal_m": round(p.horizontal_m, 1),
                               "vertical_m": round(p.vertical_m, 1)}
        by_names = {(p.first.name, p.second.name): p for p in found}
        to_hold = []
        for p in found:
            if not self.conflict(p) or p.second.name in self.held:
                continue
            if p.second.name in may_hold:
                to_hold.append(p)
            elif p.first.name in may_hold and p.first.name not in self.held:  # the other cannot be held: this one
                to_hold.append(Pair(p.second, p.first, p.horizontal_m, p.vertical_m))
        to_release = []
        airborne = {p.name for p in positions if p.airborne}
        for held, other in self.held.items():
            pair = by_names.get((other, held)) or by_names.get((held, other))
            if held not in airborne or self.clear(pair):
                to_release.append(held)
        return to_hold, to_release
