"""Take-offs in turn: vehicles whose homes share a field do not climb side by side.

Each vehicle transits on its own layer, so two vehicles meet on one level where one of them leaves its layer: the
climb from its home (and the descent to it: executive.fleet.landings). At the release, and whenever a vehicle is
released later, a vehicle is held on the ground (its start input not yet set) while a neighbour takes off: one
released before it whose home is within ``horizontal_m`` of its own, or that is within ``horizontal_m`` of its home
now (climbing beside it). It is released once every such neighbour has reached its transit layer (within
``LAYER_REACHED_M`` of it, above its own home) and is more than ``horizontal_m`` from its home. A neighbour on the
ground that stays there (its run ended, or its start refused) holds nobody.

The order is fixed: the higher layer first (then the earlier in the fleet file), so that no vehicle climbs through
the layer of a neighbour beside it; a vehicle also waits for a neighbour before it in that order that is still
waiting itself. Nobody waits for ever: a neighbour that has not cleared ``limit_s`` after its own release (on the
fleet's clock) is skipped, and said so.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from executive.mission.geodesy import distance_m

LIMIT_S = 90.0  # a neighbour released this long ago and not yet on its layer and away: skipped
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
    limit_s: float = LIMIT_S
    waiting: list[str] = field(default_factory=list)  # in their order
    released: dict[str, float] = field(default_factory=dict)  # name -> when (the fleet's clock)
    grounded: set[str] = field(default_factory=set)  # released, but its start refused: it stays on the ground
    cleared: set[tuple[str, str]] = field(default_factory=set)  # (neighbour, waiter): on its layer and away
    skipped: set[tuple[str, str]] = field(default_factory=set)
    since: dict[str, float] = field(default_factory=dict)  # waiter -> when it began waiting
    waits_for: dict[str, str] = field(default_factory=dict)  # waiter -> the neighbour it waits for now
    waited: dict[str, list[str]] = field(default_factory=dict)  # waiter -> every neighbour it waited for

    def __post_init__(self) -> None:
        self._pad = {p.name: p for p in self.pads}

    @classmethod
    def of(cls, fleet: Any, homes: Mapping[str, tuple[float, float]]) -> TakeOffs:
        """For a fleet (executive.fleet.file.Fleet) and the homes its work was planned from."""
        from executive.fleet.file import ALTITUDE
        return cls([Pad(v.name, v.index, homes[v.name], float(v.parameters.get(ALTITUDE) or 0.0))
                    for v in fleet.vehicles if v.name in homes], fleet.horizontal_m)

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

    def refused(self, name: str) -> None:
        """Its release was not taken: it stays on the ground, and holds nobody."""
        self.grounded.add(name)

    def step(self, seen: Mapping[str, Seen | None], ended: set[str], now: float, say: Say) -> list[str]:
        """The waiting vehicles to release now, in their order. ``seen``: every vehicle's telemetry now;
        ``ended``: those on the ground whose run is over (they stay there)."""
        go: list[str] = []
        for name in list(self.waiting):
            if name in ended:  # its run is over before it took off (a drop-out): nothing to release
                self.waiting.remove(name)
                continue
            other = self._blocker(name, seen, ended | self.grounded, now, say)
            if other is None:
                self.waiting.remove(name)
                self.released[name] = now
                go.append(name)
                waited = self.waited.pop(name, [])
                if waited:
                    s = now - self.since.pop(name, now)
                    say("takeoff", f"{name} released to take off after {s:.1f} s waiting for {', '.join(waited)}",
                        vehicle=name, waited_for=waited, waited_s=round(s, 1))
                self.waits_for.pop(name, None)
            elif self.waits_for.get(name) != other:
                self.waits_for[name] = other
                self.since.setdefault(name, now)
                self.waited.setdefault(name, []).append(other)
                say("takeoff_wait", f"{name} waits on the ground for {other} to take off: "
                    f"{self._why(name, other, seen)}", vehicle=name, other=other)
        return go

    def _home(self, name: str, seen: Mapping[str, Seen | None]) -> tuple[float, float]:
        s = seen.get(name)
        return s.home if s is not None and s.home is not None else self._pad[name].home

    def _apart_m(self, a: str, b: str, seen: Mapping[str, Seen | None]) -> float:
        ha, hb = self._home(a, seen), self._home(b, seen)
        return distance_m(ha[0], ha[1], hb[0], hb[1])

    def _why(self, name: str, other: str, seen: Mapping[str, Seen | None]) -> str:
        apart = self._apart_m(name, other, seen)
        if other in self.waiting:
            return f"its home {apart:.1f} m from {name}'s and its layer, {self._pad[other].layer_m:g} m, higher: it " \
                "goes first"
        if apart < self.horizontal_m:
            return f"its home {apart:.1f} m from {name}'s"
        return f"climbing within {self.horizontal_m:g} m of {name}'s home"

    def _blocker(self, name: str, seen: Mapping[str, Seen | None], stays: set[str], now: float,
                 say: Say) -> str | None:
        """The first neighbour ``name`` waits for now, or None."""
        home = self._home(name, seen)
        for other in self.order([*self.released, *self.waiting]):
            if other == name or other in stays or (other, name) in self.cleared | self.skipped:
                continue
            if other in self.waiting:  # not released yet: before this one in the order, a neighbour
                if self.waiting.index(other) < self.waiting.index(name) \
                        and self._apart_m(name, other, seen) < self.horizontal_m:
                    return other
                continue
            s = seen.get(other)
            near = self._apart_m(name, other, seen) < self.horizontal_m or (
                s is not None and distance_m(s.lat, s.lon, home[0], home[1]) < self.horizontal_m)
            if s is not None and s.airborne and s.alt_rel_m >= self._pad[other].layer_m - LAYER_REACHED_M \
                    and distance_m(s.lat, s.lon, home[0], home[1]) > self.horizontal_m:
                if near or self.waits_for.get(name) == other:
                    self.cleared.add((other, name))
                continue
            if not near:
                continue
            if now - max(self.released[other], self.since.get(name, now)) > self.limit_s:
                self.skipped.add((other, name))
                say("takeoff_skip", f"{name} waits no longer for {other}: not on its layer and away "
                    f"{self.limit_s:g} s after its release", vehicle=name, other=other)
                continue
            return other
        return None
