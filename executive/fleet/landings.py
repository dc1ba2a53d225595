"""Landings in turn: a vehicle on its way home does not come down through another's level.

Each vehicle transits on its own layer, so two vehicles meet on one level where one of them leaves its layer:
the descent at its home (and the climb of ArduCopter's RTL to RTL_ALT, or PX4's to RTL_RETURN_ALT, before it).
A vehicle on its way home is held on its layer, once within ``APPROACH_M`` beyond ``horizontal_m`` of its
landing point, while another airborne vehicle not above it (less than ``layer_m`` higher, or lower):

- is within ``horizontal_m`` of that landing point (it crosses, climbs or hovers there), or
- is on its way home along a line that passes within ``horizontal_m`` of it, or ends there (its own home is
  that close: the two land in turn).

It comes down once neither holds (``clear_margin`` × ``horizontal_m``: no hold-and-go chatter). Of two on different
layers, the lower lands first (the higher waits above). Of two on one level each in the other's way, the one over
the other's landing point already lands first, else the one earlier in the fleet file. The landing point is the
vehicle's home (the autopilot's, as its HOME_POSITION says; else the one the fleet planned from): a fleet's missions
end with RTL. A silent vehicle (executive.fleet.reckoning) is where its dead reckoning puts it, and in the way
of a landing its uncertainty further.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from executive.fleet.positions import Position, level_m
from executive.mission.geodesy import distance_m

# Held this far beyond horizontal_m of its landing point: 20 s at 10 m/s, for the hold to be taken before the
# descent also where the flight runs faster than the coordinator's clock (SITL's and the simulator's speed-up).
APPROACH_M = 200.0
M_PER_DEG = 111_195.0


def to_segment_m(point: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    """Metres from ``point`` to the segment a-b (lat, lon; flat over a field's few hundred metres)."""
    k = math.cos(math.radians(point[0]))
    ax, ay = (a[1] - point[1]) * M_PER_DEG * k, (a[0] - point[0]) * M_PER_DEG
    bx, by = (b[1] - point[1]) * M_PER_DEG * k, (b[0] - point[0]) * M_PER_DEG
    dx, dy = bx - ax, by - ay
    span = dx * dx + dy * dy
    f = 0.0 if span == 0 else max(0.0, min(1.0, -(ax * dx + ay * dy) / span))
    return math.hypot(ax + f * dx, ay + f * dy)


def _there(other: Position, landing: tuple[float, float], within_m: float) -> bool:
    return distance_m(other.lat, other.lon, landing[0], landing[1]) < within_m + other.spread_m


def _coming(other: Position, landing: tuple[float, float], homeward: set[str], within_m: float) -> bool:
    """``other`` is on its way home along a line passing within ``within_m`` of ``landing`` (or ending there)."""
    return other.name in homeward and other.home is not None and \
        to_segment_m(landing, (other.lat, other.lon), other.home) < within_m + other.spread_m


def blocks(other: Position, me: Position, homeward: set[str], horizontal_m: float, layer_m: float,
           margin: float = 1.0) -> bool:
    """``other`` keeps ``me`` (on its way home) from coming down now: not above it, and in the way."""
    within = horizontal_m * margin
    if me.home is None or other.alt_m >= me.alt_m + level_m(layer_m):
        return False
    there = _there(other, me.home, within)
    if not there and not _coming(other, me.home, homeward, within):
        return False
    if other.name in homeward and other.home is not None and me.alt_m < other.alt_m + level_m(layer_m):
        me_there = _there(me, other.home, within)
        if me_there or _coming(me, other.home, homeward, within):  # each in the other's way, on one level
            if there != me_there:
                return there  # the one over the other's landing point already lands first
            return other.index < me.index  # else the one earlier in the fleet file
    return True


def landing_waits(positions: Sequence[Position], homeward: set[str], horizontal_m: float, layer_m: float,
                  waiting: Mapping[str, str] | None = None, clear_margin: float = 1.2,
                  excused: set[tuple[str, str]] | frozenset[tuple[str, str]] = frozenset(),
                  columns: Sequence[Position] = ()) -> dict[str, str]:
    """Each vehicle on its way home that must not come down now -> the vehicle it waits for. ``waiting``: those
    held for a landing already (held, wherever they are, until clear by ``clear_margin``); ``excused``: (vehicle,
    other) where it waits no longer for that one (executive.fleet.silent_landings); ``columns``: those released and
    not yet airborne, over their homes (executive.fleet.turns): in the way, never waiting themselves."""
    waiting = waiting or {}
    flying = sorted((p for p in positions if p.airborne), key=lambda p: p.index)
    out: dict[str, str] = {}
    for me in flying:
        if me.name not in homeward or me.home is None:
            continue
        held = me.name in waiting
        if not held and distance_m(me.lat, me.lon, me.home[0], me.home[1]) > horizontal_m + APPROACH_M:
            continue  # far from its landing point yet: it flies on, on its layer
        margin = clear_margin if held else 1.0
        other = next((o for o in [*flying, *columns] if o is not me and (me.name, o.name) not in excused
                      and blocks(o, me, homeward, horizontal_m, layer_m, margin)), None)
        if other is not None:
            out[me.name] = other.name
    return out
