"""Dead reckoning of a silent vehicle: one the coordinator can no longer hear, presumed to fly its route on.

A vehicle whose executive died or whose onboard API is unreachable, last seen airborne with no emergency in
charge, is presumed to fly on the mission its autopilot holds: ArduCopter does with its ground station gone
(FS_GCS_ENABLE is 0 by default), PX4 does in a mission without a data link (NAV_DLL_ACT 0); an executive cut off
from the coordinator only by the radio flies its share itself. From its last state (where it was, when, the PoIs
of its uploaded route not yet reached in flight order, its cruise speed) it flies to each PoI in turn, holds
there, flies home and comes down at its descent speed. The uncertainty of where it is grows with the time since
(SPREAD_FRACTION of its cruise speed: a speed, wind and turns it was not heard of), and the separation watch and
landings in turn keep the others that much further away. It is forgotten FORGET_AFTER_S after its predicted
landing (with the same uncertainty in time). Once its API answers again it is tracked from its real state.
One last seen held by the coordinator's pause hovers there until the pause's lease runs out (executive.fleet.leases:
its executive resumes the mission by itself; unheard, its renewals are not taken), then flies its route on. One last
seen held otherwise (its autopilot in BRAKE or LOITER, no pause of the coordinator's) flies nowhere: nothing will
resume it, so it is presumed hovering there for what its charge has left, then coming down there (SITL: an executive
killed while its ArduCopter held in BRAKE left it hovering to the end of the flight).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from executive.fleet.positions import Position, position_of
from executive.mission.geodesy import distance_m

SPREAD_FLOOR_M = 2.0  # at the moment last heard: its fix's own error and the poll's age
SPREAD_FRACTION = 0.1  # of the distance it could have flown since: its speed, the wind, its turns
FORGET_AFTER_S = 30.0  # past its predicted landing: disarmed on the ground by then (ArduCopter's LAND_DISARM)
# The coordinator's pause (ArduCopter's BRAKE, PX4's AUTO.LOITER: executive.tree ChangeMission) and the pilot's
# position holds: an autopilot in one stays there until told otherwise, or its own failsafe.
HOLD_MODES = ("BRAKE", "LOITER", "POSHOLD", "AUTO.LOITER")
TURN_S = 2.0  # each waypoint's stop and turn (ArduCopter's WPNAV_ACCEL at 10 m/s; the simulator's turn)


@dataclass(frozen=True)
class Stop:
    """A place on its route: a PoI (``poi``: the fleet's index) or its home (``poi`` None)."""

    lat: float
    lon: float
    hold_s: float
    poi: int | None = None


@dataclass(frozen=True)
class Reckoning:
    """Where a silent vehicle is presumed to be, from ``since`` (the coordinator's monotonic() of its last state)."""

    name: str
    index: int
    since: float
    lat: float
    lon: float
    alt_m: float
    height_m: float  # above its home when last heard: what its descent has to come down
    stops: tuple[Stop, ...]  # the PoIs left in its flight order, then its home
    cruise_mps: float
    descent_mps: float
    home: tuple[float, float] | None = None

    def timeline(self) -> list[tuple[float, float, Stop]]:
        """(arrival, departure) at each stop, in seconds after ``since``."""
        out, t, lat, lon = [], 0.0, self.lat, self.lon
        for s in self.stops:
            t += distance_m(lat, lon, s.lat, s.lon) / self.cruise_mps
            stay = s.hold_s + (TURN_S if s.poi is not None else 0.0)
            out.append((t, t + stay, s))
            t += stay
            lat, lon = s.lat, s.lon
        return out

    def landed_s(self) -> float:
        """Seconds after ``since`` it is predicted down at its home."""
        plan = self.timeline()
        return (plan[-1][1] if plan else 0.0) + max(0.0, self.height_m) / self.descent_mps

    def spread_m(self, now: float) -> float:
        return SPREAD_FLOOR_M + SPREAD_FRACTION * self.cruise_mps * max(0.0, now - self.since)

    def pass_times(self) -> dict[int, float]:
        """The fleet's PoI -> the coordinator's monotonic() it is predicted to pass it."""
        return {s.poi: self.since + arrive for arrive, _, s in self.timeline() if s.poi is not None}

    def forget_at(self) -> float:
        landed = self.landed_s()
        return self.since + landed * (1.0 + SPREAD_FRACTION) + FORGET_AFTER_S

    def homeward(self, now: float) -> bool:
        """Predicted on its way home now: every PoI behind it."""
        last_poi = max((depart for _, depart, s in self.timeline() if s.poi is not None), default=0.0)
        return now - self.since >= last_poi

    def at(self, now: float) -> Position | None:
        """Its predicted position now (``spread_m`` its uncertainty), or None once it is forgotten."""
        if now >= self.forget_at():
            return None
        t = max(0.0, now - self.since)
        lat, lon, start = self.lat, self.lon, 0.0
        for arrive, depart, s in self.timeline():
            if t < arrive:
                f = (t - start) / (arrive - start) if arrive > start else 1.0
                return self._position(lat + (s.lat - lat) * f, lon + (s.lon - lon) * f, self.alt_m, True, now)
            if t < depart:
                return self._position(s.lat, s.lon, self.alt_m, True, now)
            lat, lon, start = s.lat, s.lon, depart
        down = t - start
        height = self.height_m - down * self.descent_mps
        return self._position(lat, lon, self.alt_m - (self.height_m - max(0.0, height)), height > 0.0, now)

    def _position(self, lat: float, lon: float, alt_m: float, airborne: bool, now: float) -> Position:
        return Position(self.name, self.index, lat, lon, alt_m, airborne, self.home, spread_m=self.spread_m(now))


def route_left(state: dict[str, Any] | None, numbers: Sequence[int],
               reached: set[int]) -> list[tuple[int, float, float]]:
    """The fleet's PoIs its uploaded route has not reached, in flight order, with where it flies each: its API's
    ``plan.pois`` (each with the number its run keeps and its mission seq), ``numbers[n - 1]`` the fleet's PoI."""
    out = []
    for p in sorted(((state or {}).get("plan") or {}).get("pois") or (), key=lambda p: int(p.get("seq", 0))):
        n = int(p.get("n") or 0)
        i = numbers[n - 1] if 0 < n <= len(numbers) else -1
        if i >= 0 and i not in reached:
            out.append((i, float(p["lat"]), float(p["lon"])))
    return out


def reckon(name: str, index: int, state: dict[str, Any] | None, since: float, left: Sequence[tuple[int, float, float]],
           home: tuple[float, float] | None, cruise_mps: float, descent_mps: float,
           hold_s: float = 0.0, held: bool = False, endurance_s: float = 0.0,
           layer_m: float = 0.0, lease_s: float | None = None) -> Reckoning | None:
    """Its reckoning from its last ``state`` (heard at ``since``): None where that state does not show it airborne
    with no emergency in charge (one an emergency took home is on its autopilot's failsafe, not its route).
    ``held``: the coordinator had paused it (or its mode holds: HOLD_MODES): with ``lease_s`` (the coordinator's
    pause: its lease, in the flight's seconds) it hovers there that long, then flies its route on; without,
    nothing will resume it, so it hovers where it was for what its charge has left of ``endurance_s`` (at the
    flight's rate), then comes down there.
    ``layer_m``: its transit altitude above home; last seen below it (climbing out), it flies its route there."""
    telemetry = (state or {}).get("telemetry")
    now = position_of(name, index, telemetry)
    if now is None or not now.airborne or ((state or {}).get("emergency") or {}).get("in_charge"):
        return None
    home = now.home or home
    assert telemetry is not None
    height = telemetry.get("alt_rel_m")
    if (held or telemetry.get("mode") in HOLD_MODES) and lease_s is None:
        charge = telemetry.get("battery_remaining_pct")
        left_pct = float(charge) if charge is not None and charge >= 0 else 100.0
        stops = [Stop(now.lat, now.lon, endurance_s * left_pct / 100.0)]
        return Reckoning(name, index, since, now.lat, now.lon, now.alt_m,
                         float(height) if height is not None else now.alt_m, tuple(stops),
                         max(0.5, cruise_mps), max(0.3, descent_mps), (now.lat, now.lon))
    stops = [Stop(lat, lon, hold_s, i) for i, lat, lon in left]
    if held and lease_s is not None:  # where it was paused, until its lease runs out
        stops.insert(0, Stop(now.lat, now.lon, lease_s))
    if home is not None:
        stops.append(Stop(home[0], home[1], 0.0))
    above = float(height) if height is not None else now.alt_m
    climb = max(0.0, layer_m - above) if stops else 0.0
    return Reckoning(name, index, since, now.lat, now.lon, now.alt_m + climb, above + climb, tuple(stops),
                     max(0.5, cruise_mps), max(0.3, descent_mps), home)


def apart_m(a: Position, b: Position) -> float:
    """Metres between two positions, less their uncertainties (0 where they may overlap)."""
    return max(0.0, distance_m(a.lat, a.lon, b.lat, b.lon) - a.spread_m - b.spread_m)

