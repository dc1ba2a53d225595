"""A re-plan after a drop-out gives a survivor only what its own check of the change will take: the allocation asks
the very function the vehicle's ChangeMission calls (executive.mission.changes.rest_of_flight), with the parameters
its flight has shown (flown_parameters: the endurance its pack has given, the reserve above BatteryLow's)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from executive.fleet.allocation import VehicleStart, allocate
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.changes import flown_parameters, initial, replan
from executive.mission.progress import Progress
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.types import Poi
from tests.fakes import Autopilot

pytest.importorskip("ortools")

HOME = (-30.0720, -51.1200)


def _at(east_m: float, north_m: float, origin: tuple[float, float] = HOME) -> tuple[float, float]:
    return (origin[0] + north_m / 111_195.0,
            origin[1] + east_m / (111_195.0 * math.cos(math.radians(origin[0]))))


def vehicle_check(start: VehicleStart, own: list[Poi], added: list[Poi], ordered: bool = False) -> str | None:
    """What the vehicle itself answers: its mission flying ``own`` (none reached yet), asked to add ``added``
    from where it is, with its charge and the parameters its ChangeMission plans with (start.route)."""
    assert start.route is not None
    flying, route = plan_pois(own, start.home, start.route, home=start.home)
    plan = build_mission(flying, BuildParameters(altitude_m=start.route.altitude_m), Autopilot.ARDUPILOT,
                         start.home, start.home)
    changes = initial(plan, own, route, None)
    try:
        replan(changes, plan, Progress(0, len(own), None), add=tuple(added), position=(start.lat, start.lon),
               home=start.home, autopilot=Autopilot.ARDUPILOT, charge_pct=start.charge_pct,
               route_parameters=start.route, max_added=50, ordered=ordered)
    except ValueError as exc:
        return str(exc)
    return None


def _flying_order(own: list[Poi], home: tuple[float, float], params: RouteParameters) -> list[Poi]:
    return plan_pois(own, home, params, home=home)[0]


offsets = st.tuples(st.floats(-350, 350), st.floats(-350, 350))
far = st.tuples(st.floats(-700, 700), st.floats(-700, 700))  # where a survivor is: its way home counts
vehicles = st.lists(st.fixed_dictionaries({
    "home": offsets, "at": far, "charge": st.floats(25, 100), "endurance_min": st.floats(2.5, 20),
    "flown_s": st.floats(0, 300), "used": st.floats(0, 60), "own": st.lists(offsets, min_size=1, max_size=4)}),
    min_size=1, max_size=3)


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(vehicles, st.lists(offsets, min_size=1, max_size=6))
@pytest.mark.timeout(240)
def test_what_the_allocation_gives_a_survivor_its_own_check_takes(drawn, new):
    planned = RouteParameters(altitude_m=40, endurance_min=15, battery_reserve_pct=20)
    starts, owns = [], {}
    for k, d in enumerate(drawn):
        home = _at(*d["home"])
        params = flown_parameters(
            RouteParameters(altitude_m=40 + 5 * k, endurance_min=d["endurance_min"], battery_reserve_pct=20),
            d["flown_s"], d["used"], 25.0)
        own = _flying_order([Poi(*_at(*o)) for o in d["own"]], home, params)
        owns[f"v{k}"] = own
        starts.append(VehicleStart.planned(f"v{k}", _at(*d["at"]), home, params, charge_pct=d["charge"],
                                           airborne=True, keep=own))
    pois = [Poi(*_at(*o)) for o in new]
    allocation = allocate(starts, pois, time_limit_s=0.2, compare=False)
    for s in starts:
        route = allocation.routes[s.name]
        if route:
            assert vehicle_check(s, owns[s.name], [pois[i] for i in route]) is None, (s, route)
    assert planned.endurance_min == 15  # (the planned pack is not what a survivor is held to)


# Fleet campaign seed 11, mission 1 (stepped): bravo's executive killed 92 s after the release; alpha, 50 % left
# after 88.8 s of its mission (the simulator's pack: about 3 min, not the mission's 15), was given bravo's PoI 10
# and refused it: "about 143 % of the pack".
ALPHA_HOME = (-0.0567993, -66.0096587)
ALPHA_AT = (-0.0546523, -66.0110748)
ALPHA_OWN = [Poi(-0.0551613, -66.012926), Poi(-0.0560396, -66.0110607), Poi(-0.0562785, -66.0111835),
             Poi(-0.056724, -66.0101328)]
BRAVOS = Poi(-0.0576378, -66.0097401)
MISSION = RouteParameters(altitude_m=40, endurance_min=15, battery_reserve_pct=20, max_distance_m=800)


def test_the_143_percent_refusal_of_a_campaign_mission_is_what_the_mission_plan_alone_gave():
    own = _flying_order(ALPHA_OWN, ALPHA_HOME, MISSION)
    before = VehicleStart.planned("alpha", ALPHA_AT, ALPHA_HOME, MISSION, charge_pct=50.0, airborne=True, keep=own)
    assert allocate([before], [BRAVOS], time_limit_s=0.2, compare=False).routes["alpha"] == (0,)
    alpha = VehicleStart.planned("alpha", ALPHA_AT, ALPHA_HOME, flown_parameters(MISSION, 88.8, 50.0, 25.0),
                                 charge_pct=50.0, airborne=True, keep=own)
    why = vehicle_check(alpha, own, [BRAVOS])
    assert why is not None and "143 % of the pack" in why


def test_the_coordinator_plans_a_survivor_with_what_its_flight_has_shown_and_the_143_percent_case_is_gone(tmp_path):
    from executive.fleet.coordinator import Coordinator
    from executive.tree.registry import LeafRole
    fleet = SimpleNamespace(horizontal_m=15.0, layer_m=5.0, vehicles=[])
    coordinator = Coordinator(fleet, tmp_path)
    try:
        mission = SimpleNamespace(parameters_of=lambda role: {"battery_low_pct": 25.0}
                                  if role is LeafRole.CHANGES else None)
        vehicle = SimpleNamespace(name="alpha", mission=mission, route_parameters=lambda: MISSION)
        track = SimpleNamespace(name="alpha", telemetry=lambda: {"autopilot_time_s": 1088.8,
                                                                 "battery_remaining_pct": 50.0})
        coordinator.tracks = [track]
        coordinator.mission_first["alpha"] = (1000.0, 100.0)  # as its first state with ChangeMission running
        params = coordinator._route_in_flight(vehicle)
        assert params.endurance_min == pytest.approx(88.8 * 2 / 60)
        assert params.battery_reserve_pct > 30.0  # BatteryLow's 25 + 5, and the margin for the send
        own = _flying_order(ALPHA_OWN, ALPHA_HOME, MISSION)
        alpha = VehicleStart.planned("alpha", ALPHA_AT, ALPHA_HOME, params, charge_pct=50.0, airborne=True,
                                     keep=own)
        allocation = allocate([alpha], [BRAVOS], time_limit_s=0.2, compare=False)
        assert allocation.routes["alpha"] == ()
        assert "no vehicle can fly it within its pack" in allocation.uncovered[0][1]
    finally:
        coordinator.close()


def test_a_band_handed_over_is_held_to_the_survivors_own_check_too():
    """A survivor far from home given a dropped band near home: by the allocation's leg home it fits; the
    vehicle's own check (the rest of its flight from where it is, the band in its order after its own PoI) is
    longer: it is given only the transects its own check takes."""
    from executive.fleet.band_handover import band_allocation
    from executive.mission.changes import rest_of_flight
    params = RouteParameters(altitude_m=40, endurance_min=15, battery_reserve_pct=20)
    own = [Poi(*_at(50, 600))]
    band = [Poi(*_at(40 + 20 * (k // 2), -60 if (k + k // 2) % 2 == 0 else 60), alt=40.0,
                name=f"transect {k // 2 + 1} {'entry' if k % 2 == 0 else 'exit'}") for k in range(6)]
    at = _at(0, 600)
    by_allocation = VehicleStart.planned("bravo", at, HOME, params, airborne=True, keep=own).flight_s([*own, *band])
    by_vehicle = rest_of_flight(own, band, at, params, ordered=True, home=HOME)[2].flight_time_s
    assert by_vehicle > by_allocation + 30
    charge = 20 + 100 * (by_allocation + by_vehicle) / 2 / (15 * 60)
    bravo = VehicleStart.planned("bravo", at, HOME, params, charge_pct=charge, airborne=True, keep=own)
    assert vehicle_check(bravo, own, band, ordered=True) is not None
    allocation = band_allocation([bravo], band)
    given = allocation.routes["bravo"]
    assert len(given) < len(band) and len(allocation.uncovered) == len(band) - len(given)
    assert vehicle_check(bravo, own, [band[i] for i in given], ordered=True) is None
