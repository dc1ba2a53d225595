"""The separation watch: every pair of airborne vehicles closer than ``horizontal_m`` horizontally on one level
(less than ``layer_m`` between them vertically, less the altitude hold: executive.fleet.positions.level_m); the
one of lower priority (the higher index in the fleet file) is held until they are clear again. And landings in
turn (executive.fleet.landings): a vehicle on its way home is held on its layer near its landing point while
another is in the way of its descent."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from executive.fleet.landings import landing_waits, to_segment_m
from executive.fleet.positions import Position, level_m
from executive.fleet.reckoning import apart_m
from executive.mission.geodesy import distance_m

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
# Of a pair on one level, one climbing or descending in place (under TRANSIT_MPS horizontally: a take-off's column)
# while the other flies at it: a pause of the one in the column leaves it on the other's level and closes nothing,
# so the one flying is held and the column goes on out of the level (seed 7, missions 138 and 198: bravo and
# charlie, held mid-climb at their homes on alpha's and bravo's layers, and those flew past them at 9.0 and 3.8 m).
# Let go, a held vehicle whose way runs past the other flies at it at about its cruise (ArduCopter's WPNAV_SPEED
# default, 10 m/s), whatever it closed in at when it was held.
RESUME_MPS = 10.0


@dataclass(frozen=True)
class Pair:
    first: Position  # the higher priority (lower index)
    second: Position
    horizontal_m: float
    vertical_m: float
    landing: bool = False  # the second waits to land (executive.fleet.landings), not a conflict now
    # How fast they close in (m/s; 0 moving apart or not known), horizontally and vertically; and how fast they
    # move apart horizontally (0 closing in or not known).
    closing_mps: float = 0.0
    climbing_mps: float = 0.0
    opening_mps: float = 0.0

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
    # Of those held for separation, how fast the pair closed in when it was held: about how fast it closes again
    # once the held one is let go, while the other has not moved away (clear).
    resume_mps: dict[str, float] = field(default_factory=dict)
    pauses: int = 0
    landing_waits: int = 0  # of the pauses, the holds of a vehicle waiting to land
    min_horizontal_m: float | None = None  # the closest two airborne vehicles came horizontally
    min_at: dict[str, Any] | None = None  # ... which two, and the vertical between them then
    # The closest two airborne vehicles came horizontally with less than layer_m between them vertically (a loss
    # of separation where under horizontal_m), over the flight and while either was on its way home.
    closest_level: dict[str, Any] | None = None
    closest_level_home: dict[str, Any] | None = None

    # (first, second) -> the (time, horizontal, vertical) a closing speed is measured from, and the last speeds
    # (closing, climbing, opening).
    _rates: dict[tuple[str, str], tuple[float, float, float, float, float, float]] = field(default_factory=dict)
    # vehicle -> the (time, lat, lon, altitude) its speeds are measured from, and the last ones (m/s: vertical, up;
    # horizontal).
    _moves: dict[str, tuple[float, float, float, float, float, float]] = field(default_factory=dict)

    def _speeds(self, positions: Sequence[Position], now: float | None) -> tuple[dict[str, float], dict[str, float]]:
        """Each vehicle's (vertical, horizontal) speed, from its positions RATE_WINDOW_S or more apart."""
        if now is None:
            return {}, {}
        moves = {}
        for p in positions:
            t0, lat0, lon0, alt0, up, across = self._moves.get(p.name, (now, p.lat, p.lon, p.alt_m, 0.0, 0.0))
            if now - t0 >= RATE_WINDOW_S:
                up, across = (p.alt_m - alt0) / (now - t0), distance_m(lat0, lon0, p.lat, p.lon) / (now - t0)
                t0, lat0, lon0, alt0 = now, p.lat, p.lon, p.alt_m
            moves[p.name] = (t0, lat0, lon0, alt0, up, across)
        self._moves = moves
        return ({name: m[4] for name, m in moves.items()}, {name: m[5] for name, m in moves.items()})

    def _in_column(self, pair: Pair, speeds: dict[str, float], moving: dict[str, float]) -> Position | None:
        """Of ``pair`` on one level, the one climbing or descending in place while the other flies; else None."""
        if pair.vertical_m >= level_m(self.layer_m):
            return None
        for c, o in ((pair.first, pair.second), (pair.second, pair.first)):
            if abs(speeds.get(c.name, 0.0)) >= TRANSIT_MPS and moving.get(c.name, 0.0) < TRANSIT_MPS \
                    and moving.get(o.name, 0.0) >= TRANSIT_MPS:
                return c
        return None

    def _runs_past(self, p: Position, other: Position, ways: Mapping[str, tuple[float, float]]) -> bool:
        """``p``'s way on (a straight line to the point it flies to next: ``ways``) comes within horizontal_m ×
        CLEAR_MARGIN of where ``other`` is now, closer than it is now; unknown: False."""
        to = ways.get(p.name)
        if to is None:
            return False
        passing = to_segment_m((other.lat, other.lon), (p.lat, p.lon), to)
        # Nearest where it is now: behind it or beside it, going on takes it further away.
        return passing < self.horizontal_m * CLEAR_MARGIN + other.spread_m \
            and passing < distance_m(p.lat, p.lon, other.lat, other.lon) - 0.1

    def _only_first_in_way(self, p: Pair, ways: Mapping[str, tuple[float, float]]) -> bool:
        """The first's way runs past the second, the second's is clear of the first: held, the second would stand
        in the first's way; going on, it leaves it."""
        return self._runs_past(p.first, p.second, ways) and not self._runs_past(p.second, p.first, ways)

    def _mutual_lower(self, held: Position, other: Position, ways: Mapping[str, tuple[float, float]]) -> bool:
        """Held for each other, each one's way run past the other since (their ways changed): never both held for
        ever, nor both let go at once; the one of lower priority goes on."""
        return self.held.get(other.name) == held.name and self._runs_past(other, held, ways) \
            and held.index > other.index

    @staticmethod
    def _leaving(p: Position, other: Position, speeds: dict[str, float]) -> bool:
        """``p`` passes through levels away from ``other``'s (climbing above it, or descending below it)."""
        speed = speeds.get(p.name, 0.0)
        return abs(speed) >= TRANSIT_MPS and (speed > 0) == (p.alt_m > other.alt_m)


    def conflict(self, pair: Pair) -> bool:
        """Within horizontal_m on one level, now or LOOKAHEAD_S on at the speeds they close in."""
        horizontal, vertical = pair.ahead()
        return horizontal < self.horizontal_m and vertical < level_m(self.layer_m)

    def clear(self, pair: Pair | None, resume_mps: float = 0.0) -> bool:
        """Apart by CLEAR_MARGIN, and no conflict LOOKAHEAD_S on, closing in at ``resume_mps`` (the held one's
        pair's speed when it was held) less how fast the other now moves away, where that is faster than they
        close in now. A held vehicle no longer closes in itself: its pair's speed now is the other's alone, and
        letting it go on that said clear while they still closed in (fleet campaign seed 7: missions 30 and 36,
        held at 37 and 52 m, let go a second later, and held again at 15.5 and 24.9 m, too late: 15.0 and 14.9 m)."""
        if pair is None:
            return True
        apart = pair.horizontal_m > self.horizontal_m * CLEAR_MARGIN or pair.vertical_m >= self.layer_m * CLEAR_MARGIN
        closing = max(pair.closing_mps, resume_mps - pair.opening_mps)
        return apart and not self.conflict(replace(pair, closing_mps=closing))

    def _closing(self, found: Sequence[Pair], now: float | None) -> list[Pair]:
        """``found`` with each pair's closing speeds, from its distances RATE_WINDOW_S or more ago."""
        if now is None:
            return list(found)
        out, rates = [], {}
        for p in found:
            key = (p.first.name, p.second.name)
            t0, h0, v0, closing, climbing, opening = self._rates.get(
                key, (now, p.horizontal_m, p.vertical_m, 0.0, 0.0, 0.0))
            if now - t0 >= RATE_WINDOW_S:
                dt = now - t0
                closing = max(0.0, (h0 - p.horizontal_m) / dt)
                opening = max(0.0, (p.horizontal_m - h0) / dt)
                climbing = max(0.0, (v0 - p.vertical_m) / dt)
                t0, h0, v0 = now, p.horizontal_m, p.vertical_m
            rates[key] = (t0, h0, v0, closing, climbing, opening)
            out.append(replace(p, closing_mps=closing, climbing_mps=climbing, opening_mps=opening))
        self._rates = rates
        return out

    def took(self, pair: Pair) -> None:
        """``pair.second`` took the pause asked for it."""
        self.held[pair.second.name] = pair.first.name
        self.pauses += 1
        if not pair.landing:
            self.resume_mps[pair.second.name] = pair.closing_mps
        if pair.landing:
            self.landing.add(pair.second.name)
            self.landing_waits += 1

    def let_go(self, name: str) -> None:
        self.held.pop(name, None)
        self.landing.discard(name)
        self.resume_mps.pop(name, None)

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
             columns: Sequence[Position] = (), now: float | None = None,
             ways: Mapping[str, tuple[float, float]] | None = None) -> tuple[list[Pair], list[str]]:
        """This tick's (pairs to hold the second of, vehicles to let go). ``may_hold``: the vehicles the
        coordinator may pause (flying their mission, on the way home too; not one an emergency has taken).
        ``homeward``: the vehicles on their way home (their mission's last item, or an emergency's return).
        ``excused``: (vehicle, other) where that vehicle is no longer held for the other (it lands anyway beside
        a silent one: executive.fleet.silent_landings). ``columns``: those released and not yet airborne, over
        their homes (executive.fleet.turns), for landings in turn only. ``now`` (monotonic()): the pairs' closing
        speeds are measured and a pair is held where it will be LOOKAHEAD_S on; None: where it is. ``ways``: the
        point each vehicle flies to next (its next PoI, else its home): of a pair, the one whose way runs past the
        other is held, not the other standing in it (fleet campaign seed 7, missions 36 and 53: bravo held in
        alpha's way, alpha flew on to 10.6 and 11.4 m from it); without it, the order of the file."""
        homeward = homeward or set()
        ways = ways or {}
        speeds, moving = self._speeds(positions, now)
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
            if speeds.get(name, 0.0) >= TRANSIT_MPS:
                # Climbing to its layer (an RTL's climb to RTL_ALT, its layer): held once there, not on the levels
                # it passes through (seed 7, mission 72: charlie, held at 47.6 m on its way up to 55 m, hovered on
                # bravo's 50 m layer, and bravo flew home past it at 5.7 m).
                continue
            a, b = by_name[other], by_name[name]
            if abs(a.alt_m - b.alt_m) < level_m(self.layer_m) and self._runs_past(a, b, ways):
                # Held here, on the other's level, it would stand in the other's way home: it goes on (to its
                # layer, where it is held to land after it; the pairs below keep them apart meanwhile). Seed 7,
                # mission 72: charlie, held at 53.5 m short of its 55 m layer, and bravo home at 50 m past it, 5.8 m.
                continue
            to_hold.append(Pair(a, b, apart_m(a, b), abs(a.alt_m - b.alt_m), landing=True))
        holding = {p.second.name for p in to_hold}
        stays = set(self.held) | holding
        for p in found:
            if not self.conflict(p):
                continue
            if p.second.name in stays or p.first.name in stays:
                # One held for the other stands in its way, its own way clear of the other: the other, going on,
                # would fly into it, and is held instead (this one let go below). Each in the other's way, a pause
                # cannot keep them apart: as before, the one held stays so.
                for h, o in ((p.second, p.first), (p.first, p.second)):
                    if self.held.get(h.name) == o.name and h.name not in self.landing and o.name not in stays \
                            and o.name in may_hold and self._runs_past(o, h, ways) and not self._runs_past(h, o, ways):
                        to_hold.append(replace(p, first=h, second=o))
                        holding.add(o.name)
                        stays.add(o.name)
                continue  # else never one held for another that holds itself: neither would move
            if p.first.name in may_hold and self._leaving(p.second, p.first, speeds) \
                    and not self._leaving(p.first, p.second, speeds) \
                    and p.vertical_m + abs(speeds.get(p.second.name, 0.0)) * LOOKAHEAD_S >= level_m(self.layer_m):
                to_hold.append(replace(p, first=p.second, second=p.first))  # the one passing through levels goes on
                holding.add(p.first.name)
            elif (column := self._in_column(p, speeds, moving)) is not None \
                    and (flier := p.first if column is p.second else p.second).name in may_hold:
                to_hold.append(replace(p, first=column, second=flier))  # the column goes on out of the level
                holding.add(flier.name)
            elif p.second.name in may_hold and not (p.first.name in may_hold and self._only_first_in_way(p, ways)):
                to_hold.append(p)
                holding.add(p.second.name)
            elif p.first.name in may_hold:  # the other cannot be held, or held it would stand in the first's way
                to_hold.append(replace(p, first=p.second, second=p.first))
                holding.add(p.first.name)
        to_release = []
        airborne = {p.name for p in positions if p.airborne}
        for held, other in list(self.held.items()):
            if held not in airborne or (held, other) in excused:
                to_release.append(held)
                continue
            if held in waits:  # held (or held still) to land after another
                self.held[held] = waits[held]
                self.landing.add(held)
                self.resume_mps.pop(held, None)
                continue
            pair = by_names.get((other, held)) or by_names.get((held, other))
            in_way = pair is not None and self._runs_past(by_name[held], by_name[other], ways)
            # Let go, it may close in again at the speed the pair was held at (at its cruise at least where its way
            # runs past the other), even where that speed was the other's and its own way looks clear: judged clear
            # on its way alone, charlie let go came within 9.6 m of bravo (seed 7, mission 93); held so, a vehicle
            # may wait behind one hovering near until its own battery_low return, which is never held.
            resume = max(self.resume_mps.get(held, 0.0), RESUME_MPS if in_way else 0.0)
            if self.clear(pair, resume):
                to_release.append(held)  # clear again
            elif other in self.held and (other in self.landing or not in_way or self._mutual_lower(
                    by_name[held], by_name[other], ways)):
                # The other holds too, waiting to land, or held and not in this one's way: this one goes on.
                to_release.append(held)
        return to_hold, to_release
