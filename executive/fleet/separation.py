"""The separation watch: every pair of airborne vehicles closer than ``horizontal_m`` horizontally on one level
(less than ``layer_m`` between them vertically, less the altitude hold: executive.fleet.positions.level_m); the
one of lower priority (the higher index in the fleet file) is held until they are clear again. And landings in
turn (executive.fleet.landings): a vehicle on its way home is held on its layer near its landing point while
another is in the way of its descent."""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from executive.fleet.landings import landing_waits
from executive.fleet.positions import Position, level_m
from executive.fleet.reckoning import apart_m

CLEAR_MARGIN = 1.2  # clear again beyond this many horizontal_m (or layer_m vertically): no pause/resume chatter
# A pause stops a vehicle this long after the watch sees the pair: the next poll of its API (0.25 s), the
# coordinator's tick (0.2 s), the pause's round trip through its API and its autopilot, and the braking (5 m/s at
# ArduCopter's WPNAV_ACCEL of 2.5 m/s^2: 1 s, 5 m). A pair closing in is held where it will be by then, not where
# it is (fleet campaign seed 7, missions 4 and 15: held at 15.x m, they came within 14.6 and 14.8 m).
LOOKAHEAD_S = 2.0
RATE_WINDOW_S = 0.5  # a pair's closing speed from its distances this far apart (positions come 4 times a second)
# Climbing or descending faster than this, a vehicle is passing through levels (a take-off to its layer, a
# return's climb). Of a pair on one level, one passing through it away from the other's altitude, out of its level
# within LOOKAHEAD_S, goes on; the other is held (a pause stops its climb too), the order of the file notwithstanding
# (seed 1, mission 15: charlie, held mid-climb 1 m above bravo, stayed on bravo's level while bravo climbed on to
# its layer and flew to within 8.8 m).
TRANSIT_MPS = 1.0


@dataclass(frozen=True)
class Pair:
    first: Position  # the higher priority (lower index)
    second: Position
    horizontal_m: float
    vertical_m: float
    landing: bool = False  # the second waits to land (executive.fleet.landings), not a conflict now
    # How fast they close in (m/s; 0 moving apart or not known), horizontally and vertically.
    closing_mps: float = 0.0
    climbing_mps: float = 0.0

    def ahead(self) -> tuple[float, float]:
        """(horizontal, vertical) apart LOOKAHEAD_S on at the speeds they close in now."""
        return (max(0.0, self.horizontal_m - self.closing_mps * LOOKAHEAD_S),
                max(0.0, self.vertical_m - self.climbing_mps * LOOKAHEAD_S))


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

    # (first, second) -> the (time, horizontal, vertical) a closing speed is measured from, and the last speeds.
    _rates: dict[tuple[str, str], tuple[float, float, float, float, float]] = field(default_factory=dict)
    # vehicle -> the (time, altitude) its vertical speed is measured from, and the last speed (m/s, up).
    _climbs: dict[str, tuple[float, float, float]] = field(default_factory=dict)

    def _vertical_speeds(self, positions: Sequence[Position], now: float | None) -> dict[str, float]:
        if now is None:
            return {}
        climbs = {}
        for p in positions:
            t0, alt0, speed = self._climbs.get(p.name, (now, p.alt_m, 0.0))
            if now - t0 >= RATE_WINDOW_S:
                speed, t0, alt0 = (p.alt_m - alt0) / (now - t0), now, p.alt_m
            climbs[p.name] = (t0, alt0, speed)
        self._climbs = climbs
        return {name: speed for name, (_, _, speed) in climbs.items()}

    @staticmethod
    def _leaving(p: Position, other: Position, speeds: dict[str, float]) -> bool:
        """``p`` passes through levels away from ``other``'s (climbing above it, or descending below it)."""
        speed = speeds.get(p.name, 0.0)
        return abs(speed) >= TRANSIT_MPS and (speed > 0) == (p.alt_m > other.alt_m)


    def conflict(self, pair: Pair) -> bool:
        """Within horizontal_m on one level, now or LOOKAHEAD_S on at the speeds they close in."""
        horizontal, vertical = pair.ahead()
        return horizontal < self.horizontal_m and vertical < level_m(self.layer_m)

    def clear(self, pair: Pair | None) -> bool:
        if pair is None:
            return True
        apart = pair.horizontal_m > self.horizontal_m * CLEAR_MARGIN or pair.vertical_m >= self.layer_m * CLEAR_MARGIN
        return apart and not self.conflict(pair)

    def _closing(self, found: Sequence[Pair], now: float | None) -> list[Pair]:
        """``found`` with each pair's closing speeds, from its distances RATE_WINDOW_S or more ago."""
        if now is None:
            return list(found)
        out, rates = [], {}
        for p in found:
            key = (p.first.name, p.second.name)
            t0, h0, v0, closing, climbing = self._rates.get(key, (now, p.horizontal_m, p.vertical_m, 0.0, 0.0))
            if now - t0 >= RATE_WINDOW_S:
                dt = now - t0
                closing = max(0.0, (h0 - p.horizontal_m) / dt)
                climbing = max(0.0, (v0 - p.vertical_m) / dt)
                t0, h0, v0 = now, p.horizontal_m, p.vertical_m
            rates[key] = (t0, h0, v0, closing, climbing)
            out.append(replace(p, closing_mps=closing, climbing_mps=climbing))
        self._rates = rates
        return out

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
             columns: Sequence[Position] = (), now: float | None = None) -> tuple[list[Pair], list[str]]:
        """This tick's (pairs to hold the second of, vehicles to let go). ``may_hold``: the vehicles the
        coordinator may pause (flying their mission, on the way home too; not one an emergency has taken).
        ``homeward``: the vehicles on their way home (their mission's last item, or an emergency's return).
        ``excused``: (vehicle, other) where that vehicle is no longer held for the other (it lands anyway beside
        a silent one: executive.fleet.silent_landings). ``columns``: those released and not yet airborne, over
        their homes (executive.fleet.turns), for landings in turn only. ``now`` (monotonic()): the pairs' closing
        speeds are measured and a pair is held where it will be LOOKAHEAD_S on; None: where it is."""
        homeward = homeward or set()
        speeds = self._vertical_speeds(positions, now)
        found = self._closing([p for p in pairs(positions) if (p.first.name, p.second.name) not in excused
                               and (p.second.name, p.first.name) not in excused], now)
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
            if p.first.name in may_hold and self._leaving(p.second, p.first, speeds) \
                    and not self._leaving(p.first, p.second, speeds) \
                    and p.vertical_m + abs(speeds.get(p.second.name, 0.0)) * LOOKAHEAD_S >= level_m(self.layer_m):
                to_hold.append(replace(p, first=p.second, second=p.first))  # the one passing through levels goes on
                holding.add(p.first.name)
            elif p.second.name in may_hold:
                to_hold.append(p)
                holding.add(p.second.name)
            elif p.first.name in may_hold:  # the other cannot be held
                to_hold.append(replace(p, first=p.second, second=p.first))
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
