"""A vehicle released to take off and not yet airborne (arming) occupies its home's column for landings in turn: a
neighbour on its way home waits on its layer (seen on the simulator at speed-up 10 before: one came down 6.3 m from
the other's climb, 3.8 m vertically). Not for ever, and not one that stays on the ground (executive.fleet.turns)."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from executive.fleet.coordinator import Coordinator
from executive.fleet.positions import Position
from executive.fleet.separation import SeparationWatch
from executive.fleet.takeoffs import Pad, Seen, TakeOffs
from executive.fleet.turns import columns
from executive.fleet.vehicles import FLYING, VehicleTrack
from executive.schema.clock import monotonic

HOME = (-30.0720, -51.1200)


def at(east_m: float, north_m: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north_m / 111_195.0, HOME[1] + east_m / (111_195.0 * math.cos(math.radians(HOME[0])))


def pair() -> TakeOffs:
    """alpha and bravo 8 m apart, layers 40 and 45 m."""
    return TakeOffs([Pad("alpha", 0, at(0), 40.0), Pad("bravo", 1, at(8), 45.0)], 15.0, 5.0)


def said(*_: Any, **__: Any) -> None:
    pass


def test_released_on_the_ground_it_is_a_column_until_seen_airborne() -> None:
    q = pair()
    q.released = {"bravo": 0.0}
    ground = Seen(*at(8), 0.0, False)
    assert q.columns({"bravo": ground}, set(), 1.0, {"bravo": 10.0}) == ["bravo"]
    assert q.columns({"bravo": Seen(*at(8), 2.0, True)}, set(), 2.0, {"bravo": 11.0}) == []
    assert q.columns({"bravo": ground}, set(), 3.0, {"bravo": 12.0}) == []  # once lifted, a real position
    assert q.columns({"bravo": ground}, {"bravo"}, 1.0, {}) == []


def test_a_column_lasts_the_limit_on_its_own_autopilots_clock_and_never_for_one_refused() -> None:
    q = pair()
    q.released = {"alpha": 0.0, "bravo": 0.0}
    q.refused("alpha")
    ground = Seen(*at(8), 0.0, False)
    assert q.columns({"bravo": ground}, set(), 0.0, {"bravo": 100.0}) == ["bravo"]
    assert q.columns({"bravo": ground}, set(), 1.0, {"bravo": 100.0 + q.limit_s}) == ["bravo"]
    assert q.columns({"bravo": ground}, set(), 2.0, {"bravo": 101.0 + q.limit_s}) == []


def test_a_neighbour_coming_home_waits_on_its_layer_for_the_one_arming_beside_its_landing_point() -> None:
    alpha = Position("alpha", 0, *at(100), 110.0, True, at(0))  # on its way home, 100 m out, on its layer
    bravo_ground = Position("bravo", 1, *at(8), 70.0, False, at(8))
    column = Position("bravo", 1, *at(8), 70.0, True, at(8))
    assert SeparationWatch(15.0, 5.0).step([alpha, bravo_ground], {"alpha"}, {"alpha"}) == ([], [])
    hold, _ = SeparationWatch(15.0, 5.0).step([alpha, bravo_ground], {"alpha"}, {"alpha"}, columns=[column])
    assert [(p.second.name, p.first.name, p.landing) for p in hold] == [("alpha", "bravo", True)]


def test_the_coordinator_holds_a_landing_beside_one_released_and_still_arming(tmp_path: Path, executives) -> None:
    vehicles = [SimpleNamespace(name=n, index=k, parameters={"altitude_m": 40.0 + 5 * k})
                for k, n in enumerate(("alpha", "bravo"))]
    c = Coordinator(SimpleNamespace(horizontal_m=15.0, layer_m=5.0, vehicles=vehicles), tmp_path)
    c.homes = {"alpha": at(0), "bravo": at(8)}
    c.takeoffs = TakeOffs.of(c.fleet, c.homes)
    c.takeoffs.resume([], ["bravo"], 0.0)  # bravo released; alpha flew first and comes home
    alpha = VehicleTrack("alpha", 0, executives("alpha"))
    alpha.status = FLYING
    alpha.state = {"telemetry": {"lat_deg": at(100)[0], "lon_deg": at(100)[1], "alt_msl_m": 110.0, "armed": True,
                                 "on_ground": False, "home_lat_deg": at(0)[0], "home_lon_deg": at(0)[1]},
                   "progress": {"pois_total": 1, "reached": [1], "next": None, "current_seq": 3},
                   "plan": {"pois": [{"n": 1, "seq": 2, "lat": at(300)[0], "lon": at(300)[1]}]},
                   "emergency": {"in_charge": None}}
    bravo = VehicleTrack("bravo", 1, executives("bravo"))
    bravo.status = FLYING
    bravo.state = {"telemetry": {"lat_deg": at(8)[0], "lon_deg": at(8)[1], "alt_msl_m": 70.0, "armed": False,
                                 "on_ground": True}, "emergency": {"in_charge": None}}
    c.tracks = [alpha, bravo]
    assert [p.name for p in columns(c.takeoffs, c.tracks, monotonic())] == ["bravo"]
    c._separation()
    c.close()
    assert executives.asked == ["alpha"]
    pause = [e for e in c.log.events if e["kind"] == "pause"]
    assert [(e["vehicle"], e["other"], e["why"]) for e in pause] == [("alpha", "bravo", "landing")]
