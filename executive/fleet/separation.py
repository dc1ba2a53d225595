"""The separation watch: every pair of airborne vehicles closer than ``horizontal_m`` horizontally on one level
(less than ``layer_m`` between them vertically, less the altitude hold: executive.fleet.positions.level_m); the
one of lower priority (the higher index in the fleet file) is held until they are clear again. And landings in
turn (executive.fleet.landings): a vehicle on its way home is held on its layer near its landing point while
another is in the way of its descent."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from executive.fleet.landings import landing_waits
from executive.fleet.positions import Position, level_m
from executive.fleet.reckoning import apart_m

CLEAR_MARGIN = 1.2  # clear again beyond this many horizontal_m (or layer_m vertically): no pause/resume chatter


@dataclass(frozen=True)
class Pair:
    first: Position  # the higher priority (lower index)
    second: Position
    horizontal_m: float
    vertical_m: float
    landing: bool = False  # the second waits to land (executive.fleet.landings), not a conflict now


def pairs(positions: Sequence[Position]) -> list[Pair]:
    """Every pair of airborne vehicles, the higher-priority one first; apart by their distance less their
    uncertainties (a silent vehicle's dead reckoning: executive.fleet.reckoning)."""
    flying = sorted((p for p in positions if p.airborne), key=lambda p: p.index)
    return [Pair(a, b, apart_m(a, b), abs(a.alt_m - b.alt_m)) for a, b in itertools.combinations(flying, 2)]


def _closest(p: Pair, way_home: bool) -> dict[str, Any]:
    return {"vehicles": [p.first.name, p.second.name], "horizontal_m": round(p.horizontal_m, 1),
            "vertical_m": round(p.vertical_m, 1), "way_home": way_home}


@dataclass
class SeparationWatch:
    """Which vehicles to hold and which to let go, tick by tick; the closest approach and the pauses, counted."""

    horizontal_m: float
    layer_m: float
    held: dict[str, str] = field(default_factory=dict)  # held vehicle -> the vehicle it gives way to
    landing: set[str] = field(default_factory=set)  # of those held, the ones waiting to land
    pauses: int = 0
    landing_waits: int = 0  # of the pauses, the holds of a vehicle waiting to land
    min_horizontal_m: float | None = None  # the closest two airborne vehicles came horizontally
    min_at: dict[str, Any] | None = None  # ... which two, and the vertical between them then
    # The closest two airborne vehicles came horizontally with less than layer_m between them vertically (a loss
    # of separation where under horizontal_m), over the flight and while either was on its way home.
    closest_level: dict[str, Any] | None = None
    closest_level_home: dict[str, Any] | None = None

    def conflict(self, pair: Pair) -> bool:
        return pair.horizontal_m < self.horizontal_m and pair.vertical_m < level_m(self.layer_m)

    def clear(self, pair: Pair | None) -> bool:
        return pair is None or pair.horizontal_m > self.horizontal_m * CLEAR_MARGIN \
            or pair.vertical_m >= self.layer_m * CLEAR_MARGIN

    def took(self, pair: Pair) -> None:
        """``pair.second`` took the pause asked for it."""
        self.held[pair.second.name] = pair.first.name
        self.pauses += 1
        if pair.landing:
            self.landing.add(pair.second.name)
            self.landing_waits += 1

    def let_go(self, name: str) -> None:
        self.held.pop(name, None)
        self.landing.discard(name)

    def _measure(self, found: Sequence[Pair], homeward: set[str]) -> None:
        for p in found:
            if p.first.spread_m or p.second.spread_m:
                continue  # a silent vehicle's predicted position: no measure of how close they came
            if self.min_horizontal_m is None or p.horizontal_m < self.min_horizontal_m:
                self.min_horizontal_m = p.horizontal_m
                self.min_at = {"vehicles": [p.first.name, p.second.name], "horizontal_m": round(p.horizontal_m, 1),
                               "vertical_m": round(p.vertical_m, 1)}
            if p.vertical_m >= level_m(self.layer_m):
                continue
            way_home = p.first.name in homeward or p.second.name in homeward
            if self.closest_level is None or p.horizontal_m < self.closest_level["horizontal_m"]:
                self.closest_level = _closest(p, way_home)
            if way_home and (self.closest_level_home is None
                             or p.horizontal_m < self.closest_level_home["horizontal_m"]):
                self.closest_level_home = _closest(p, way_home)

    def step(self, positions: Sequence[Position], may_hold: set[str], homeward: set[str] | None = None,
             excused: set[tuple[str, str]] | frozenset[tuple[str, str]] = frozenset(),
             columns: Sequence[Position] = ()) -> tuple[list[Pair], list[str]]:
        """This tick's (pairs to hold the second of, vehicles to let go). ``may_hold``: the vehicles the
        coordinator may pause (flying their mission, on the way home too; not one an emergency has taken).
        ``homeward``: the vehicles on their way home (their mission's last item, or an emergency's return).
        ``excused``: (vehicle, other) where that vehicle is no longer held for the other (it lands anyway beside
        a silent one: executive.fleet.silent_landings). ``columns``: those released and not yet airborne, over
        their homes (executive.fleet.turns), for landings in turn only."""
        homeward = homeward or set()
        found = [p for p in pairs(positions) if (p.first.name, p.second.name) not in excused
                 and (p.second.name, p.first.name) not in excused]
        self._measure(found, homeward)
        by_names = {(p.first.name, p.second.name): p for p in found}
        by_name = {p.name: p for p in [*positions, *columns]}
        waits = landing_waits(positions, homeward, self.horizontal_m, self.layer_m,
                              {n: o for n, o in self.held.items() if n in self.landing}, CLEAR_MARGIN, excused, columns)
        to_hold = []
        for name, other in waits.items():
            if name in self.held or name not in may_hold:
                continue
            a, b = by_name[other], by_name[name]
            to_hold.append(Pair(a, b, apart_m(a, b), abs(a.alt_m - b.alt_m), landing=True))
        holding = {p.second.name for p in to_hold}
        stays = set(self.held) | holding
        for p in found:
            if not self.conflict(p) or p.second.name in stays or p.first.name in stays:
                continue  # never one held for another that holds itself: neither would move
            if p.second.name in may_hold:
                to_hold.append(p)
                holding.add(p.second.name)
            elif p.first.name in may_hold:
                to_hold.append(Pair(p.second, p.first, p.horizontal_m, p.vertical_m))  # the other cannot be held
                holding.add(p.first.name)
        to_release = []
        airborne = {p.name for p in positions if p.airborne}
        for held, other in list(self.held.items()):
            if held not in airborne or (held, other) in excused:
                to_release.append(held)
            elif held in waits:  # held (or held still) to land after another
                self.held[held] = waits[held]
                self.landing.add(held)
            elif self.clear(by_names.get((other, held)) or by_names.get((held, other))) or other in self.held:
                to_release.append(held)  # clear again, or the other holds too (waiting to land): this one goes on
        return to_hold, to_release
