"""On its way home, from what the vehicle is doing (executive.fleet.way_home): holding at its last PoI (every PoI
reached: the simulator's MISSION_ITEM_REACHED comes at the start of a waypoint's hold) is not; its mission past that
PoI's item, or a return or landing mode of its autopilot, is. Take-offs in turn no longer wait for one holding."""

from __future__ import annotations

import math
from typing import Any

from executive.fleet.takeoffs import Pad, TakeOffs
from executive.fleet.turns import now_of
from executive.fleet.vehicles import FLYING, VehicleTrack
from executive.fleet.way_home import heading_home, no_poi_left

HOME = (-30.0720, -51.1200)


def at(east_m: float, north_m: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north_m / 111_195.0, HOME[1] + east_m / (111_195.0 * math.cos(math.radians(HOME[0])))


BRAVO_HOME = at(8)
LAST = at(33)  # its last PoI, 25 m east of its home


def track(where: tuple[float, float], current_seq: int | None, mode: str = "AUTO", next_poi: int | None = None,
          name: str = "bravo", index: int = 1) -> VehicleTrack:
    t = VehicleTrack(name, index, None)
    t.status = FLYING
    t.state = {"telemetry": {"lat_deg": where[0], "lon_deg": where[1], "alt_rel_m": 45.0, "armed": True,
                             "on_ground": False, "mode": mode, "mission_current_seq": current_seq,
                             "home_lat_deg": BRAVO_HOME[0], "home_lon_deg": BRAVO_HOME[1]},
               "progress": {"pois_total": 2, "reached": [1, 2] if next_poi is None else [1], "next": next_poi},
               "plan": {"pois": [{"n": 1, "seq": 1, "lat": at(100)[0], "lon": at(100)[1]},
                                 {"n": 2, "seq": 2, "lat": LAST[0], "lon": LAST[1]}]},
               "emergency": {"in_charge": None}}
    return t


def test_holding_at_its_last_poi_it_is_not_on_its_way_home() -> None:
    holding = track(LAST, 2)
    assert no_poi_left(holding) and not heading_home(holding)
    assert heading_home(track(at(28), 3))  # its RTL item under way
    assert heading_home(track(LAST, 2, mode="RTL")) and heading_home(track(LAST, 2, mode="AUTO.RTL"))
    assert not heading_home(track(at(60), 1, next_poi=2))


def test_without_the_mission_s_item_it_is_told_by_where_it_is() -> None:
    assert not heading_home(track(LAST, None))
    assert heading_home(track(at(15), None))


def test_a_take_off_does_not_wait_for_a_neighbour_holding_at_its_last_poi_near_home() -> None:
    q = TakeOffs([Pad("alpha", 0, HOME, 40.0), Pad("bravo", 1, at(8), 45.0)], 15.0, 5.0)
    q.waiting, q.released = ["alpha"], {"bravo": 0.0}
    q.cleared.add(("bravo", "alpha"))  # it took off and left long ago
    said: list[tuple[str, dict[str, Any]]] = []

    def say(kind: str, message: str, **fields: Any) -> None:
        said.append((kind, fields))

    alpha = VehicleTrack("alpha", 0, None)
    holding = now_of([alpha, track(LAST, 2)])  # over its last PoI, 25 m from its home
    assert q.step(holding.seen, holding.ended, 1.0, say, holding.homeward) == ["alpha"]
    q.waiting = ["alpha"]
    coming = now_of([alpha, track(at(28), 3)])  # past it, on its RTL: it lands first
    assert q.step(coming.seen, coming.ended, 2.0, say, coming.homeward) == []
    assert said[-1] == ("takeoff_wait", {"vehicle": "alpha", "other": "bravo"})
