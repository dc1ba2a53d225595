"""Take-offs and landings in turn, as the coordinator feeds them: what every vehicle is doing now, from its track
(executive.fleet.vehicles), for executive.fleet.takeoffs and executive.fleet.landings.

A vehicle released to take off but not yet in the air (arming, spinning up: ArduCopter takes a few seconds from
the start to leaving the ground, more on a loaded SITL) is not airborne, so the separation watch and landings in
turn would not see it; a neighbour could start its descent beside the climb that follows (seen on the simulator
at speed-up 10: 6.3 m apart at 3.8 m vertically). Until it is seen airborne it occupies its home's column: to
landings in turn it is a vehicle over its home, at the ground, so that a neighbour on its way home waits on its
layer for it to climb out (TakeOffs.columns, at most ``limit_s`` on its own autopilot's clock: one that never
leaves the ground holds nobody for ever).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from executive.fleet.executives import START_INPUT
from executive.fleet.positions import Position, position_of
from executive.fleet.takeoffs import Seen, TakeOffs, seen_of
from executive.fleet.vehicles import COMPLETED, DROPPED_OUT, IDLE, LANDED, UNREACHABLE, VehicleTrack
from executive.fleet.way_home import heading_home

DONE = (COMPLETED, LANDED, UNREACHABLE, IDLE)


def ended(v: VehicleTrack) -> bool:
    """Its run is over (landed, completed, or dropped out and ended): no longer in anyone's way."""
    return v.status in DONE or (v.status == DROPPED_OUT and v.exit_code is not None)


@dataclass(frozen=True)
class Now:
    """Every vehicle now, as take-offs in turn read it."""

    seen: dict[str, Seen | None]
    ended: set[str]  # on the ground for good: its run is over
    homeward: set[str]  # on its way home (executive.fleet.way_home), or an emergency's return
    clocks: dict[str, float]  # its autopilot's seconds (the API's autopilot_time_s)


def now_of(tracks: Sequence[VehicleTrack]) -> Now:
    seen = {t.name: seen_of(t.telemetry()) for t in tracks}
    # Its run over and down (its summary's landed_at), whatever its last state read said; else as last seen
    # (one dropped out may fly on).
    gone = {t.name for t in tracks if t.status in DONE or (ended(t) and (
        (t.result or {}).get("landed_at") or not getattr(seen[t.name], "airborne", False)))}
    homeward = {t.name for t in tracks if heading_home(t) or t.emergency()}
    clocks = {t.name: float(c) for t in tracks if (c := (t.telemetry() or {}).get("autopilot_time_s"))}
    return Now(seen, gone, homeward, clocks)


def gated(t: VehicleTrack) -> bool:
    """An api: vehicle (an executive the coordinator did not start) on the ground whose own tree waits on the
    fleet's start input (WaitForStart on ``fleet_start``, as the coordinator's gated tree does): the coordinator
    can release it, so it takes off in turn like the others."""
    state = t.state or {}
    start = (state.get("inputs") or {}).get(START_INPUT)
    return isinstance(start, dict) and not start.get("value") and not (state.get("telemetry") or {}).get("armed")


def join(takeoffs: TakeOffs, tracks: Sequence[VehicleTrack], now: float) -> None:
    """api: vehicles the coordinator does not release (they take off on their own): each counts as released, a
    neighbour in the way while it climbs out, from when it is first seen armed."""
    for t in tracks:
        if t.executive is not None and not t.executive.started and (t.telemetry() or {}).get("armed") \
                and t.name not in takeoffs.waiting:
            takeoffs.join(t.name, now)


def columns(takeoffs: TakeOffs | None, tracks: Sequence[VehicleTrack], now: float) -> list[Position]:
    """The vehicles released to take off and not yet airborne, each where landings in turn see it: over its home
    (the autopilot's, else the one the fleet planned from), at the ground, airborne to them."""
    if takeoffs is None:
        return []
    join(takeoffs, tracks, now)
    if not takeoffs.released:
        return []
    state = now_of(tracks)
    out = []
    for t in tracks:
        if t.name not in takeoffs.columns(state.seen, state.ended, now, state.clocks):
            continue
        home = takeoffs.home_of(t.name, state.seen)
        at = position_of(t.name, t.index, t.telemetry())
        alt = at.alt_m if at is not None else 0.0
        out.append(Position(t.name, t.index, home[0], home[1], alt, True, home) if at is None
                   else replace(at, lat=home[0], lon=home[1], alt_m=alt, airborne=True, home=home))
    return out


def take_offs(takeoffs: TakeOffs | None, tracks: Sequence[VehicleTrack], now: float, say: Any) -> list[str]:
    """Those waiting on the ground to take off in turn that go now (TakeOffs.step)."""
    if takeoffs is None or not takeoffs.waiting:
        return []
    join(takeoffs, tracks, now)
    s = now_of(tracks)
    return takeoffs.step(s.seen, s.ended, now, say, s.homeward, s.clocks)
