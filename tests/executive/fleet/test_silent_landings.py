"""A vehicle waiting to land beside a silent vehicle presumed hovering over its landing point waits no longer than
its own reserve allows: then it lands anyway, said in the coordinator's log, held neither to land in turn nor by
the watch on its way down (executive.fleet.silent_landings)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

from executive.fleet.coordinator import Coordinator
from executive.fleet.positions import Position
from executive.fleet.separation import SeparationWatch
from executive.fleet.silent_landings import SilentLandings, floor_pct
from executive.fleet.vehicles import DROPPED_OUT, FLYING, VehicleTrack
from executive.mission.route.estimate import RouteParameters
from executive.schema.clock import monotonic
from executive.sim.geometry import offset

HOME = (-30.072, -51.12)  # alpha's landing point; bravo, unheard, hovers over it, 5 m below alpha's layer
ALPHA_HOME = Position("alpha", 0, *offset(*HOME, 50.0, 0.0), 110.0, True, HOME)
BRAVO = Position("bravo", 1, *HOME, 105.0, True, offset(*HOME, 0.0, 300.0), spread_m=4.0)


class Said(list[tuple[str, str, dict[str, Any]]]):
    def __call__(self, kind: str, message: str, **fields: Any) -> None:
        self.append((kind, message, fields))


def test_the_floor_is_its_reserve_or_its_in_flight_checks_whichever_higher_with_the_descent_on_top() -> None:
    route = RouteParameters(altitude_m=40.0, descent_speed_mps=2.0, endurance_min=15.0, battery_reserve_pct=20.0)
    plain = SimpleNamespace(route_parameters=lambda: route, mission=None)
    assert abs(floor_pct(plain) - (30.0 + 100 * 20 / 900)) < 1e-9  # battery_low 25 + 5, and 20 s of descent
    high = SimpleNamespace(route_parameters=lambda: RouteParameters(altitude_m=40.0, descent_speed_mps=2.0,
                                                                    endurance_min=15.0, battery_reserve_pct=40.0),
                           mission=None)
    assert abs(floor_pct(high) - (40.0 + 100 * 20 / 900)) < 1e-9


def test_it_waits_while_its_charge_is_above_its_floor_then_lands_anyway_and_says_so() -> None:
    watch, landings, said = SeparationWatch(15.0, 5.0), SilentLandings(), Said()
    hold, _ = watch.step([ALPHA_HOME, BRAVO], {"alpha"}, {"alpha"})
    assert [(p.second.name, p.first.name, p.landing) for p in hold] == [("alpha", "bravo", True)]
    watch.took(hold[0])
    waiting = {n: o for n, o in watch.held.items() if n in watch.landing}

    excused = landings.step(waiting, {"bravo"}, {"alpha": 40.0}, lambda n: 32.0, said)
    assert excused == set() and said == []
    assert watch.step([ALPHA_HOME, BRAVO], {"alpha"}, {"alpha"}, excused) == ([], [])  # still waits
    assert landings.step(waiting, set(), {"alpha": 10.0}, lambda n: 32.0, said) == set()  # heard: no such rule

    excused = landings.step(waiting, {"bravo"}, {"alpha": 31.5}, lambda n: 32.0, said)
    assert excused == {("alpha", "bravo")}
    assert [(k, f["vehicle"], f["other"], f["charge_pct"], f["floor_pct"]) for k, _, f in said] == \
        [("landing_anyway", "alpha", "bravo", 31.5, 32.0)]
    assert "alpha lands anyway beside bravo" in said[0][1]
    assert watch.step([ALPHA_HOME, BRAVO], {"alpha"}, {"alpha"}, excused) == ([], ["alpha"])
    watch.let_go("alpha")

    # Coming down over its home beside bravo's presumed hover: held by nobody, said once.
    down = Position("alpha", 0, *offset(*HOME, 3.0, 0.0), 104.0, True, HOME)
    assert watch.step([down, BRAVO], {"alpha"}, {"alpha"}, excused) == ([], [])
    assert [p.second.name for p in watch.step([down, BRAVO], {"alpha"}, {"alpha"})[0]] == ["alpha"]  # without
    landings.step(waiting, {"bravo"}, {"alpha": 20.0}, lambda n: 32.0, said)
    assert len(said) == 1


def _telemetry(where: tuple[float, float], alt_msl: float, charge: float) -> dict[str, Any]:
    return {"lat_deg": where[0], "lon_deg": where[1], "alt_msl_m": alt_msl, "alt_rel_m": alt_msl - 70.0,
            "armed": True, "on_ground": False, "battery_remaining_pct": charge}


def test_the_coordinator_resumes_a_vehicle_held_for_a_silent_one_once_at_its_floor(tmp_path: Path,
                                                                                    executives) -> None:
    route = RouteParameters(altitude_m=40.0, descent_speed_mps=2.0, endurance_min=15.0, battery_reserve_pct=20.0)
    vehicles = [SimpleNamespace(name=n, index=k, route_parameters=lambda: route, mission=None)
                for k, n in enumerate(("alpha", "bravo"))]
    c = Coordinator(SimpleNamespace(horizontal_m=15.0, layer_m=5.0, vehicles=vehicles), tmp_path)
    c.save = lambda: None  # type: ignore[method-assign]
    alpha = VehicleTrack("alpha", 0, executives("alpha"))
    alpha.status, alpha.held_by = FLYING, "bravo"
    alpha.state = {"telemetry": {**_telemetry(offset(*HOME, 50.0, 0.0), 110.0, 31.0),
                                 "home_lat_deg": HOME[0], "home_lon_deg": HOME[1]},
                   "progress": {"pois_total": 1, "reached": [1], "next": None}, "emergency": {"in_charge": None}}
    bravo = VehicleTrack("bravo", 1, executives("bravo"), status=DROPPED_OUT)
    bravo.held_by = "alpha"  # killed while held: presumed hovering there for what its 50 % has left
    bravo.state = {"telemetry": _telemetry(HOME, 105.0, 50.0), "emergency": {"in_charge": None}}
    bravo.last_ok = monotonic() - 5.0
    c.tracks = [alpha, bravo]
    c.watch.held, c.watch.landing = {"alpha": "bravo"}, {"alpha"}  # held already to land after it
    c._separation()
    c.close()
    assert executives.asked == ["resume alpha"]
    kinds = [(e["kind"], e.get("vehicle"), e.get("other")) for e in c.log.events]
    assert kinds == [("landing_anyway", "alpha", "bravo"), ("resume", "alpha", None)]
