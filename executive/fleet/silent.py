"""Silent vehicles: dropped out because the coordinator cannot hear them, presumed to fly on.

A vehicle dropped out with its executive dead without a summary (killed) or its onboard API unanswered, last seen
airborne with no emergency in charge, flies its uploaded route on (executive.fleet.reckoning): the separation watch
and landings in turn see it where its dead reckoning puts it, not where it was last heard, and forget it after its
predicted landing. Its PoIs are re-planned over the others at once (executive.fleet.dropouts), each reported as
possibly flown twice, with the time it is predicted to pass it.

Once its API answers again, showing its mission still flying with PoIs of its share ahead (an API silent because of
the radio: its executive flew on), it is tracked from its real state again and those PoIs are its own again: each
survivor that took one and has not reached it is asked to skip it (the API's skip), and the vehicle is counted
flying again, so that two vehicles do not fly one route at one time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from executive.api.client import ApiError
from executive.fleet.leases import PAUSE_LEASE_S
from executive.fleet.positions import Position, position_of
from executive.fleet.reckoning import Reckoning, reckon, route_left
from executive.fleet.vehicles import DROPPED_OUT, VehicleTrack
from executive.mission.types import Poi

HEARD_S = 1.0  # its API answered within this (4 polls): its real state is used again


def flight_rate(clock: Sequence[Sequence[float]], default: float, span_s: float = 5.0) -> float:
    """Its autopilot's seconds per coordinator second, from its clock samples (VehicleTrack.clock: wall time
    against GLOBAL_POSITION_INT.time_boot_ms) over the last ``span_s`` at least: SITL's --speedup, the simulator's;
    ``default`` where they do not say."""
    if len(clock) < 2:
        return default
    w1, a1 = clock[-1]
    w0, a0 = next(((w, a) for w, a in reversed(clock[:-1]) if w1 - w >= span_s), clock[0])
    rate = (a1 - a0) / (w1 - w0) if w1 > w0 else 0.0
    return rate if 0.1 <= rate <= 1000.0 else default


def unheard(t: VehicleTrack, now: float) -> bool:
    """Dropped out and not heard now, its run's own summary never read (killed, or its API silent)."""
    return t.status == DROPPED_OUT and not t.result and now - t.last_ok > HEARD_S


@dataclass
class SilentVehicles:
    """The coordinator's reckonings of the vehicles it cannot hear, by name."""

    speedup: float = 1.0  # the flights' seconds per coordinator second (SITL's and the simulator's speed-up)
    reckonings: dict[str, Reckoning] = field(default_factory=dict)

    def reckoning(self, t: VehicleTrack, route: Any, home: tuple[float, float] | None,
                  pois: Sequence[Poi]) -> Reckoning | None:
        """Its reckoning from its last state (made once per last state heard)."""
        r = self.reckonings.get(t.name)
        if r is not None and r.since == t.last_ok:
            return r
        state, since = t.snapshot()
        left = route_left(state, t.numbers, t.reached) or [(i, pois[i].lat, pois[i].lon) for i in t.left()]
        rate = flight_rate(t.clock, self.speedup)
        r = reckon(t.name, t.index, state, since, left, home, route.cruise_speed_mps * rate,
                   route.descent_speed_mps * rate, route.hold_s, held=t.held_by is not None,
                   endurance_s=route.endurance_min * 60.0 / rate, layer_m=route.altitude_m,
                   lease_s=PAUSE_LEASE_S * rate if t.held_by is not None else None)
        if r is None:
            self.reckonings.pop(t.name, None)
        else:
            self.reckonings[t.name] = r
        return r

    def positions(self, tracks: Sequence[VehicleTrack], now: float, routes: Callable[[str], Any],
                  homes: dict[str, tuple[float, float]], pois: Sequence[Poi],
                  ended: Callable[[VehicleTrack], bool]) -> tuple[list[Position], set[str]]:
        """Every vehicle's position for the separation watch (a silent one's predicted), and the silent ones
        predicted on their way home."""
        out, homeward = [], set()
        for t in tracks:
            if t.executive is None:
                continue
            r = self.reckoning(t, routes(t.name), homes.get(t.name), pois) if unheard(t, now) else None
            if r is not None:  # (one an emergency had taken: where it was last heard, as before)
                p = r.at(now)
                if p is not None:
                    out.append(p)
                    if r.homeward(now):
                        homeward.add(t.name)
                continue
            if ended(t):
                continue
            p = position_of(t.name, t.index, t.telemetry())
            if p is not None:
                out.append(p if p.home is not None or t.name not in homes else replace(p, home=homes[t.name]))
        return out, homeward

    def heard_again(self, t: VehicleTrack, now: float) -> bool:
        """A vehicle reckoned silent whose API answers again: tracked from its real state from now on."""
        return t.name in self.reckonings and t.status == DROPPED_OUT and now - t.last_ok <= HEARD_S

    def forget(self, name: str) -> None:
        self.reckonings.pop(name, None)


def _taken_ahead(back: VehicleTrack, others: Sequence[VehicleTrack]) -> list[tuple[VehicleTrack, int]]:
    """(another flying, a PoI of ``back``'s still ahead in its own route that the other holds, not reached)."""
    ahead = {i for i, _, _ in route_left(back.state, back.numbers, back.reached)}
    return [(s, i) for s in others if s is not back and s.flying() for i in s.left() if i in ahead]


def its_own_again(back: VehicleTrack, others: Sequence[VehicleTrack]) -> dict[str, list[int]]:
    """``back``'s PoIs still ahead in its own route that the others took from it and have not reached: skipped
    on each of them (its API's skip, by the number its run keeps), and ``back``'s own again. What each skipped."""
    out: dict[str, list[int]] = {}
    for s, i in _taken_ahead(back, others):
        n = s.numbers.index(i) + 1 if i in s.numbers else 0
        if s.executive is None or not n:
            continue
        try:
            answer = s.executive.client(timeout_s=5.0).skip(n, wait_s=5)
        except ApiError:
            continue
        if answer.accepted:
            s.assigned.remove(i)
            out.setdefault(s.name, []).append(i)
    return out


def still_taken(back: VehicleTrack, others: Sequence[VehicleTrack]) -> dict[str, list[int]]:
    """``back``'s PoIs ahead that another still holds (its skip refused or not answered): each flies them."""
    out: dict[str, list[int]] = {}
    for s, i in _taken_ahead(back, others):
        out.setdefault(s.name, []).append(i)
    return out


def possibly_twice(r: Any, reckoning: Reckoning | None, survivors: Sequence[VehicleTrack], event: float) -> None:
    """Mark on re-allocation ``r`` each PoI of the silent drop-out's predicted to be flown by it as well as by the
    survivor that took it: its predicted pass, seconds after the drop-out was seen (``event``)."""
    if reckoning is None:
        return
    taken = {i: v.name for v in survivors for i in v.assigned}
    for i, at in sorted(reckoning.pass_times().items(), key=lambda kv: kv[1]):
        if i in taken:
            r.possibly_twice.append({"poi": i, "by": taken[i], "pass_s": round(at - event, 1)})
