"""Take-offs in turn: vehicles whose homes share a field do not climb side by side.

Each vehicle transits on its own layer, so two vehicles meet on one level where one of them leaves its layer: the
climb from its home (and the descent to it: executive.fleet.landings). At the release, and whenever a vehicle is
released later, a vehicle is held on the ground (its start input not yet set) while a neighbour takes off: one
released before it whose home is within ``horizontal_m`` of its own, or that is within ``horizontal_m`` of its home
now (climbing beside it). It is released once every such neighbour has reached its transit layer (within
``LAYER_REACHED_M`` of it, above its own home) and is more than ``horizontal_m`` from its home. It also waits while
any airborne vehicle is within ``horizontal_m`` of its home lower than ``layer_m`` above the layer it climbs to,
and while a neighbour (its home within ``horizontal_m``) is on its way home: that one lands first.
A neighbour on the ground that stays there (its run ended, or its start refused) holds nobody.

The order is fixed: the higher layer first (then the earlier in the fleet file), so that no vehicle climbs through
the layer of a neighbour beside it; a vehicle also waits for a neighbour before it in that order that is still
waiting itself. Nobody waits for ever: a neighbour still in the way ``limit_s`` after it first held this one (on
the waiting vehicle's own autopilot clock) is skipped, and said so. Vehicles the coordinator did not start
(``api:``) take part where it can: one whose own tree waits on the fleet's start input is released in turn as the
others are; one that takes off on its own is a neighbour released before them from when it is seen armed
(executive.fleet.turns).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from executive.mission.geodesy import distance_m

LIMIT_S = 180.0  # a neighbour in the way this long (the waiting vehicle's autopilot's seconds): skipped
LAYER_REACHED_M = 1.0  # on its layer: within this of its transit altitude above its home

Say = Callable[..., Any]  # FleetLog.write(kind, message, **fields)


@dataclass(frozen=True)
class Pad:
    """Where one vehicle takes off, and the layer it climbs to."""

    name: str
    index: int
    home: tuple[float, float]
    layer_m: float  # its transit altitude above its home


@dataclass(frozen=True)
class Seen:
    """One vehicle now, from its API's telemetry."""

    lat: float
    lon: float
    alt_rel_m: float
    airborne: bool
    home: tuple[float, float] | None = None  # the autopilot's (HOME_POSITION), once it has one


def seen_of(telemetry: Mapping[str, Any] | None) -> Seen | None:
    t = telemetry or {}
    if t.get("lat_deg") is None or t.get("lon_deg") is None or (t["lat_deg"] == 0 and t["lon_deg"] == 0):
        return None
    home = None
    if t.get("home_lat_deg") is not None and t.get("home_lon_deg") is not None:
        home = (float(t["home_lat_deg"]), float(t["home_lon_deg"]))
    return Seen(float(t["lat_deg"]), float(t["lon_deg"]), float(t.get("alt_rel_m") or 0.0),
                bool(t.get("armed")) and not t.get("on_ground", False), home)


@dataclass
class TakeOffs:
    """Who is released now, who waits on the ground for whom; ``step`` once a tick."""

    pads: Sequence[Pad]
    horizontal_m: float
    layer_m: float
    limit_s: float = LIMIT_S
    waiting: list[str] = field(default_factory=list)  # in their order
    released: dict[str, float] = field(default_factory=dict)  # name -> when (the fleet's clock)
    grounded: set[str] = field(default_factory=set)  # released, but its start refused: it stays on the ground
    cleared: set[tuple[str, str]] = field(default_factory=set)  # (neighbour, waiter): on its layer and away
    skipped: set[tuple[str, str]] = field(default_factory=set)
    since: dict[str, float] = field(default_factory=dict)  # waiter -> when it began waiting
    waits_for: dict[str, str] = field(default_factory=dict)  # waiter -> the neighbour it waits for now
    waited: dict[str, list[str]] = field(default_factory=dict)  # waiter -> every neighbour it waited for
    lifted: set[str] = field(default_factory=set)  # released and seen airborne since: out of its home's column

    def __post_init__(self) -> None:
        self._pad = {p.name: p for p in self.pads}
        self._homeward: frozenset[str] | set[str] = frozenset()
        self._clocks: Mapping[str, float] = {}
        self._blocked: dict[tuple[str, str], tuple[bool, float]] = {}  # (neighbour, waiter) -> since, on which clock
        self._column: dict[str, tuple[bool, float]] = {}  # released, on the ground -> since, on which clock
        self._since_clock: dict[str, float] = {}  # waiter -> its autopilot's seconds when it began waiting

    @classmethod
    def of(cls, fleet: Any, homes: Mapping[str, tuple[float, float]]) -> TakeOffs:
        """For a fleet (executive.fleet.file.Fleet) and the homes its work was planned from."""
        from executive.fleet.file import ALTITUDE
        return cls([Pad(v.name, v.index, homes[v.name], float(v.parameters.get(ALTITUDE) or 0.0))
                    for v in fleet.vehicles if v.name in homes], fleet.horizontal_m, fleet.layer_m,
                   float(getattr(fleet, "takeoff_limit_s", LIMIT_S)))

    def order(self, names: Sequence[str]) -> list[str]:
        """The higher layer first, then the earlier in the fleet file."""
        return sorted(names, key=lambda n: (-self._pad[n].layer_m, self._pad[n].index))

    def start(self, names: Sequence[str], now: float, say: Say) -> list[str]:
        """The release: of ``names`` (every vehicle the coordinator releases), the ones to release now."""
        self.waiting = self.order([n for n in names if n in self._pad])
        return self.step({}, set(), now, say)

    def resume(self, waiting: Sequence[str], released: Sequence[str], now: float) -> None:
        """A coordinator started again (--attach): ``waiting`` still on the ground, the others released."""
        self.waiting = self.order([n for n in waiting if n in self._pad])
        self.released = {n: now for n in released if n in self._pad}

    def join(self, name: str, now: float) -> None:
        """A vehicle the coordinator does not release (an api: vehicle taking off on its own), seen taking off:
        from now a neighbour released before the ones waiting, in the way while it climbs out."""
        if name in self._pad and name not in self.released and name not in self.waiting:
            self.released[name] = now

    def lapsed(self, name: str, now: float) -> None:
        """It took off by itself, its hold lapsed (executive.fleet.leases): released from ``now``."""
        if name in self.waiting:
            self.waiting.remove(name)
        self.released[name] = now
        for waits in (self.waits_for, self.since, self.waited):
            waits.pop(name, None)

    def refused(self, name: str) -> None:
        """Its release was not taken: it stays on the ground, and holds nobody."""
        self.grounded.add(name)

    def step(self, seen: Mapping[str, Seen | None], ended: set[str], now: float, say: Say,
             homeward: frozenset[str] | set[str] = frozenset(), clocks: Mapping[str, float] | None = None) -> list[str]:
        """The waiting vehicles to release now, in their order. ``seen``: every vehicle's telemetry now;
        ``ended``: those on the ground whose run is over (they stay there); ``homeward``: those on their way home
        (a neighbour coming home lands first); ``clocks``: each vehicle's own autopilot's seconds, which the limit
        is counted on for the vehicle that waits (SITL's and the simulator's speed-up), else ``now``."""
        self._homeward = homeward
        self._clocks = clocks or {}
        go: list[str] = []
        for name in list(self.waiting):
            if name in ended:  # its run is over before it took off (a drop-out): nothing to release
                self.waiting.remove(name)
                continue
            if name in self.since and name in self._clocks:  # waiting: counted on its clock from when first heard
                self._since_clock.setdefault(name, self._clocks[name])
            other = self._blocker(name, seen, ended | self.grounded, now, say)
            if other is None:
                self.waiting.remove(name)
                self.released[name] = now
                go.append(name)
                waited = self.waited.pop(name, [])
                if waited:
                    s, on = self._waited_s(name, now)
                    say("takeoff", f"{name} released to take off after {s:.1f} s waiting for {', '.join(waited)}",
                        vehicle=name, waited_for=waited, waited_s=round(s, 1), clock=on)
                self.waits_for.pop(name, None)
            elif self.waits_for.get(name) != other:
                self.waits_for[name] = other
                self.since.setdefault(name, now)
                if name in self._clocks:
                    self._since_clock.setdefault(name, self._clocks[name])
                self.waited.setdefault(name, []).append(other)
                say("takeoff_wait", f"{name} waits on the ground: {self._why(name, other, seen)}", vehicle=name,
                    other=other)
        return go

    def _waited_s(self, name: str, now: float) -> tuple[float, str]:
        """How long ``name`` waited, and on which clock: its own autopilot's (the limit's clock) where it was heard
        both when it began waiting and now, else the fleet's."""
        since, clock = self.since.pop(name, now), self._since_clock.pop(name, None)
        if clock is not None and name in self._clocks and self._clocks[name] >= clock:
            return self._clocks[name] - clock, "autopilot"
        return now - since, "wall"

    def columns(self, seen: Mapping[str, Seen | None], ended: set[str], now: float,
                clocks: Mapping[str, float]) -> list[str]:
        """The vehicles released and not yet seen airborne (arming, spinning up): each occupies its home's column
        for landings in turn (executive.fleet.turns), at most ``limit_s`` (its own autopilot's seconds, else
        ``now``'s). Not one whose start was refused or whose run ended: it stays on the ground."""
        out = []
        for name in self.released:
            if name in ended or name in self.grounded or name in self.lifted:
                continue
            s = seen.get(name)
            if s is not None and s.airborne:
                self.lifted.add(name)
                continue
            own = name in clocks
            clock = clocks[name] if own else now
            kind, since = self._column.setdefault(name, (own, clock))
            if kind != own:  # its autopilot's clock heard only now: counted from here
                self._column[name] = (own, clock)
            elif clock - since > self.limit_s:
                continue
            out.append(name)
        return out

    def home_of(self, name: str, seen: Mapping[str, Seen | None]) -> tuple[float, float]:
        """Where it takes off: its autopilot's home once it has one, else the one the fleet planned from."""
        return self._home(name, seen)

    def _home(self, name: str, seen: Mapping[str, Seen | None]) -> tuple[float, float]:
        s = seen.get(name)
        return s.home if s is not None and s.home is not None else self._pad[name].home

    def _apart_m(self, a: str, b: str, seen: Mapping[str, Seen | None]) -> float:
        ha, hb = self._home(a, seen), self._home(b, seen)
        return distance_m(ha[0], ha[1], hb[0], hb[1])

    def _why(self, name: str, other: str, seen: Mapping[str, Seen | None]) -> str:
        apart, s = self._apart_m(name, other, seen), seen.get(other)
        if other in self.waiting:
            return f"{other} takes off first: its home {apart:.1f} m from {name}'s and its layer, " \
                f"{self._pad[other].layer_m:g} m, higher"
        if self._landing(name, other, seen):
            return f"{other} comes home to land {apart:.1f} m from {name}'s home: it lands first"
        if other in self.released and (other, name) not in self.cleared:
            return f"{other} takes off first: its home {apart:.1f} m from {name}'s" if apart < self.horizontal_m \
                else f"{other} climbs within {self.horizontal_m:g} m of {name}'s home"
        home = self._home(name, seen)
        at = f"{distance_m(s.lat, s.lon, home[0], home[1]):.1f} m from {name}'s home at {s.alt_rel_m:.0f} m" \
            if s is not None else f"over {name}'s home"
        return f"{other} is {at}, under {name}'s layer and layer_m above it"

    def _over(self, name: str, s: Seen, seen: Mapping[str, Seen | None]) -> bool:
        """``s`` is airborne over ``name``'s home, lower than ``layer_m`` above the layer ``name`` climbs to (its
        height above its own home: homes that close share their ground): in ``name``'s climb, landing there too."""
        home = self._home(name, seen)
        return s.airborne and distance_m(s.lat, s.lon, home[0], home[1]) < self.horizontal_m \
            and s.alt_rel_m < self._pad[name].layer_m + self.layer_m

    def _landing(self, name: str, other: str, seen: Mapping[str, Seen | None]) -> bool:
        """``other``, airborne, is on its way home to land within ``horizontal_m`` of ``name``'s home, and about
        to come down (within 2 x horizontal_m of its landing point; farther, landings in turn hold it on its layer
        once this one is in the air). Its way home is its mission's last item: with a hold at its last PoI, that
        hold too, so not farther."""
        s, home = seen.get(other), self._home(other, seen)
        return other in self._homeward and s is not None and s.airborne \
            and self._apart_m(name, other, seen) < self.horizontal_m \
            and distance_m(s.lat, s.lon, home[0], home[1]) < 2 * self.horizontal_m

    def _climbing(self, name: str, other: str, seen: Mapping[str, Seen | None]) -> bool:
        """``other``, released before ``name``, has not yet reached its layer and left ``name``'s home behind."""
        if other not in self.released or (other, name) in self.cleared:
            return False
        home, s = self._home(name, seen), seen.get(other)
        near = self._apart_m(name, other, seen) < self.horizontal_m or (
            s is not None and distance_m(s.lat, s.lon, home[0], home[1]) < self.horizontal_m)
        if s is not None and s.airborne and s.alt_rel_m >= self._pad[other].layer_m - LAYER_REACHED_M \
                and distance_m(s.lat, s.lon, home[0], home[1]) > self.horizontal_m:
            if near or self.waits_for.get(name) == other:
                self.cleared.add((other, name))
            return False
        return near

    def _blocker(self, name: str, seen: Mapping[str, Seen | None], stays: set[str], now: float,
                 say: Say) -> str | None:
        """The first neighbour ``name`` waits for now, or None."""
        for other in self.order(list(self._pad)):
            if other == name or other in stays or (other, name) in self.skipped:
                continue
            if other in self.waiting:  # not released yet: before this one in the order, a neighbour
                if self.waiting.index(other) < self.waiting.index(name) \
                        and self._apart_m(name, other, seen) < self.horizontal_m:
                    return other
                continue
            s = seen.get(other)
            if not ((s is not None and self._over(name, s, seen)) or self._landing(name, other, seen)
                    or self._climbing(name, other, seen)):
                # Out of its way now: a later hold by it (coming home to land, say) counts the limit afresh.
                self._blocked.pop((other, name), None)
                continue
            own = name in self._clocks
            clock = self._clocks[name] if own else now
            kind, since = self._blocked.setdefault((other, name), (own, clock))
            if kind != own:  # its autopilot's clock seen only now: counted from here
                self._blocked[(other, name)] = (own, clock)
            elif clock - since > self.limit_s:
                self.skipped.add((other, name))
                say("takeoff_skip", f"{name} waits no longer for {other}: still in the way of its take-off "
                    f"{self.limit_s:g} s on", vehicle=name, other=other, limit_s=self.limit_s)
                continue
            return other
        return None
