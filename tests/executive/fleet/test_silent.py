"""A silent vehicle (dropped out unheard, airborne, no emergency) dead-reckoned along its uploaded route: the
separation watch holds the others beside where it is predicted, not where it was last heard; it is forgotten after
its predicted landing; heard again, its PoIs are its own again."""

from __future__ import annotations

from types import SimpleNamespace

from executive.api.client import Answer
from executive.fleet.positions import Position
from executive.fleet.reckoning import FORGET_AFTER_S
from executive.fleet.separation import SeparationWatch
from executive.fleet.silent import SilentVehicles, flight_rate, its_own_again
from executive.fleet.vehicles import DROPPED_OUT, FLYING, VehicleTrack
from executive.mission.geodesy import distance_m
from executive.mission.route.estimate import RouteParameters
from executive.mission.types import Poi
from executive.sim.geometry import offset

HOME = (-30.072, -51.12)
NORTH = offset(*HOME, 400.0, 0.0)  # bravo's PoI, 400 m north of home
POIS = [Poi(*NORTH)]
ROUTE = RouteParameters(altitude_m=30.0, cruise_speed_mps=10.0, descent_speed_mps=2.0)


class Executive:
    def __init__(self) -> None:
        self.skipped: list[int] = []

    def client(self, timeout_s: float = 2.0) -> SimpleNamespace:
        def skip(n: int, wait_s: float | None = None) -> Answer:
            self.skipped.append(n)
            return Answer(201, "accepted", None, {})
        return SimpleNamespace(skip=skip)


def _state(lat: float, lon: float, poi_n: int = 1, emergency: str | None = None) -> dict:
    return {"telemetry": {"lat_deg": lat, "lon_deg": lon, "alt_msl_m": 100.0, "alt_rel_m": 30.0, "armed": True,
                          "on_ground": False, "home_lat_deg": HOME[0], "home_lon_deg": HOME[1]},
            "plan": {"pois": [{"n": poi_n, "seq": 2, "lat": NORTH[0], "lon": NORTH[1]}]},
            "emergency": {"in_charge": emergency}}


def _silent(last_ok: float = 0.0, emergency: str | None = None) -> VehicleTrack:
    """bravo, last heard at home's north-going leg start (at ``last_ok``), its one PoI 400 m north ahead."""
    t = VehicleTrack("bravo", 1, Executive(), numbers=[0], assigned=[0], status=DROPPED_OUT)  # type: ignore[arg-type]
    t.state, t.last_ok = _state(*HOME, emergency=emergency), last_ok
    return t


def _positions(silent: SilentVehicles, tracks: list[VehicleTrack], now: float) -> list[Position]:
    return silent.positions(tracks, now, lambda n: ROUTE, {}, POIS, lambda t: False)[0]


def test_a_silent_vehicle_is_predicted_along_its_route_with_a_growing_uncertainty() -> None:
    silent = SilentVehicles()
    at_10, at_20 = _positions(silent, [_silent()], 10.0)[0], _positions(silent, [_silent()], 20.0)[0]
    assert abs(distance_m(*HOME, at_10.lat, at_10.lon) - 100.0) < 1.0  # 10 s at 10 m/s north
    assert abs(distance_m(*HOME, at_20.lat, at_20.lon) - 200.0) < 1.0
    assert 0 < at_10.spread_m < at_20.spread_m and at_10.airborne
    # At the PoI after 40 s (and its turn), home again 40 s later, then 15 s coming down 30 m at 2 m/s.
    r = silent.reckonings["bravo"]
    assert abs(r.landed_s() - (40 + 2 + 40 + 15)) < 1.5
    assert _positions(silent, [_silent()], r.landed_s() + 1)[0].airborne is False
    assert _positions(silent, [_silent()], r.forget_at() + 0.1) == []  # down and forgotten
    assert r.forget_at() > r.landed_s() + FORGET_AFTER_S
    last_heard = _positions(SilentVehicles(), [_silent(emergency="battery_low")], 10.0)[0]  # its failsafe's
    assert last_heard.spread_m == 0.0 and (last_heard.lat, last_heard.lon) == HOME


def test_the_watch_holds_beside_the_predicted_position_not_the_last_heard() -> None:
    """alpha hovers 5 m from where bravo was last heard; bravo flew on north 30 s ago: alpha is not held; alpha
    where bravo is predicted now is held (bravo, unheard, cannot be)."""
    near_stale = offset(*HOME, 5.0, 0.0)
    alpha = VehicleTrack("alpha", 0, Executive(), status=FLYING)  # type: ignore[arg-type]
    alpha.state, alpha.last_ok = _state(*near_stale), 30.0
    tracks = [alpha, _silent()]
    hold, _ = SeparationWatch(15.0, 5.0).step(_positions(SilentVehicles(), tracks, 30.0), {"alpha"})
    assert hold == []
    alpha.state = _state(*offset(*HOME, 305.0, 0.0))
    hold, _ = SeparationWatch(15.0, 5.0).step(_positions(SilentVehicles(), tracks, 30.0), {"alpha"})
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "alpha")]


def test_a_vehicle_heard_again_takes_its_pois_back_from_the_one_that_took_them() -> None:
    """bravo's PoI 0 went to alpha (alpha's number 3) in the re-plan; bravo's API answers again, PoI 0 still ahead
    in its route: alpha skips its number 3."""
    back = _silent(last_ok=50.0)
    alpha = VehicleTrack("alpha", 0, Executive(), numbers=[1, 2, 0], assigned=[1, 2, 0],  # type: ignore[arg-type]
                         status=FLYING)
    silent = SilentVehicles()
    silent.reckoning(back, ROUTE, None, POIS)
    assert silent.heard_again(back, 50.5)
    assert its_own_again(back, [alpha, back]) == {"alpha": [0]}
    assert alpha.executive.skipped == [3] and alpha.assigned == [1, 2]  # type: ignore[union-attr]


def test_the_flight_runs_at_its_autopilot_clock_rate() -> None:
    """SITL at --speedup 10 under a coordinator on the wall clock: reckoned 10 times as fast."""
    assert flight_rate([[100.0 + k, 10.0 * k] for k in range(10)], 1.0) == 10.0
    assert flight_rate([], 3.0) == 3.0 and flight_rate([[1.0, 5.0], [1.0, 5.0]], 1.0) == 1.0
    fast = _silent()
    fast.clock = [[-10.0 + k, 10.0 * k] for k in range(11)]
    at = _positions(SilentVehicles(), [fast], 2.0)[0]
    assert abs(distance_m(*HOME, at.lat, at.lon) - 200.0) < 1.0  # 2 s of the coordinator's: 20 of the flight's


def test_a_silent_drop_outs_pois_taken_are_reported_possibly_flown_twice() -> None:
    from executive.fleet.dropouts import Reallocation
    from executive.fleet.silent import possibly_twice
    from executive.fleet.summary import summary_lines
    bravo = _silent()
    alpha = VehicleTrack("alpha", 0, Executive(), assigned=[0], status=FLYING)  # type: ignore[arg-type]
    r = Reallocation("bravo", "its onboard API has not answered for 10 s", [0])
    possibly_twice(r, SilentVehicles().reckoning(bravo, ROUTE, None, POIS), [alpha], 12.0)
    assert r.possibly_twice == [{"poi": 0, "by": "alpha", "pass_s": 28.0}]  # 40 s from its last state, seen 12 s on
    s = {"fleet": "f", "result": "completed", "pois_flown": 1, "pois_total": 1, "exit_code": 0, "vehicles": [],
         "makespan": {"planned_s": 1, "flown_s": 1, "single_vehicle_s": 1}, "reallocations": [r.as_json()],
         "pois_uncovered": [], "separation": {"min_horizontal_m": 20.0, "pauses": 0}, "folder": "x"}
    assert "    possibly flown twice (bravo unheard, presumed flying its route on): PoI 1 by alpha (its pass " \
           "predicted 28 s after)" in summary_lines(s)


def test_one_last_seen_paused_by_the_coordinator_hovers_out_its_lease_then_flies_on() -> None:
    """Killed while the coordinator held it (ArduCopter in BRAKE, the pause's lease 10 s): it hovers there until
    the lease runs out (its executive resumes the mission by itself), then flies its route on."""
    from executive.fleet.leases import PAUSE_LEASE_S
    held = _silent()
    held.held_by = "alpha"
    held.state["telemetry"]["mode"] = "BRAKE"  # type: ignore[index]
    silent = SilentVehicles()
    at = _positions(silent, [held], PAUSE_LEASE_S - 1.0)[0]
    assert (at.lat, at.lon) == HOME and at.airborne
    on = _positions(silent, [held], PAUSE_LEASE_S + 10.0)[0]
    assert abs(distance_m(*HOME, on.lat, on.lon) - 100.0) < 1.0  # 10 s north at 10 m/s after its lease


def test_one_last_seen_in_a_hold_not_the_coordinators_hovers_until_its_charge_is_spent() -> None:
    """Its autopilot in BRAKE, no pause of the coordinator's (the pilot's, a failsafe): nothing resumes it."""
    braking = _silent()
    braking.state["telemetry"]["mode"] = "BRAKE"  # type: ignore[index]
    braking.state["telemetry"]["battery_remaining_pct"] = 50  # type: ignore[index]
    silent = SilentVehicles()
    assert (lambda p: (p.lat, p.lon))(_positions(silent, [braking], 30.0)[0]) == HOME
    assert abs(silent.reckonings["bravo"].landed_s() - (ROUTE.endurance_min * 60 / 2 + 15)) < 1.0


def test_one_last_seen_climbing_out_is_reckoned_on_its_layer() -> None:
    """Killed 3 m up after take-off: its autopilot climbs on to its layer (30 m) and flies its route there."""
    low = _silent()
    low.state["telemetry"].update(alt_rel_m=3.0, alt_msl_m=73.0)  # type: ignore[index]
    at = _positions(SilentVehicles(), [low], 10.0)[0]
    assert at.alt_m == 100.0


def test_landings_in_turn_keep_a_silent_vehicles_uncertainty_clear_of_a_landing() -> None:
    """alpha home-bound 100 m out; bravo predicted 20 m from alpha's landing point, 10 m uncertain: alpha waits."""
    from executive.fleet.landings import landing_waits
    alpha = Position("alpha", 0, *offset(*HOME, 100.0, 0.0), 100.0, True, HOME)
    bravo = Position("bravo", 1, *offset(*HOME, 20.0, 0.0), 100.0, True, NORTH)
    assert landing_waits([alpha, bravo], {"alpha"}, 15.0, 5.0) == {}
    from dataclasses import replace
    assert landing_waits([alpha, replace(bravo, spread_m=10.0)], {"alpha"}, 15.0, 5.0) == {"alpha": "bravo"}
