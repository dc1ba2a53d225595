"""The work split over a fleet: each PoI once, each route within its own pack by PlanRoute's estimate and rule."""

import itertools
import math
import sys

import pytest

from executive.fleet.allocation import VehicleStart, allocate
from executive.mission.route.estimate import FlightModel, RouteParameters, Stop, estimate_flight_s
from executive.mission.types import Poi

pytest.importorskip("ortools")

HOME = (-30.0720, -51.1200)


def destination(lat, lon, bearing_deg, metres):
    from pyproj import Geod
    lon2, lat2, _ = Geod(ellps="WGS84").fwd(lon, lat, bearing_deg, metres)
    return lat2, lon2


def grid(n, origin=HOME, spacing_m=60.0, east_m=100.0):
    """n PoIs on a square grid east of ``origin``."""
    side = math.ceil(math.sqrt(n))
    pois = []
    for k in range(n):
        north, east = (k // side) * spacing_m, east_m + (k % side) * spacing_m
        lat, lon = destination(*origin, 0.0, north)
        lat, lon = destination(lat, lon, 90.0, east)
        pois.append(Poi(lat, lon, where=f"test:{k + 1}"))
    return pois


def start(name, at=HOME, endurance_s=900.0, charge=100.0, reserve=20.0, altitude=40.0, keep=()):
    return VehicleStart(name, at[0], at[1], at, FlightModel(endurance_s=endurance_s), charge, reserve, altitude,
                        keep=tuple(keep))


def independent_estimate(s, pois):
    """PlanRoute's estimate, called here as PlanRoute calls it (start = home, closed)."""
    stops = [Stop(p.lat, p.lon, p.alt if p.alt is not None else s.altitude_m, p.hold_s or 0.0) for p in pois]
    return estimate_flight_s((s.lat, s.lon), stops, True, s.model)


def near(lat, lon, metres_east):
    return destination(lat, lon, 90.0, metres_east)


def test_every_poi_once_and_each_route_estimated_as_planroute_does():
    pois = grid(30)
    starts = [start("alpha"), start("bravo", near(*HOME, 3), altitude=45), start("charlie", near(*HOME, 6),
                                                                               altitude=50)]
    a = allocate(starts, pois, time_limit_s=1)
    flown = sorted(i for route in a.routes.values() for i in route)
    assert flown == list(range(len(pois))) and not a.uncovered
    for s in starts:
        route = [pois[i] for i in a.routes[s.name]]
        assert a.estimates_s[s.name] == pytest.approx(independent_estimate(s, route), abs=0.01)
        assert a.estimates_s[s.name] <= 0.8 * 900
    assert a.makespan_s == max(a.estimates_s.values())
    assert a.single_vehicle_s is not None and a.makespan_s < 0.75 * a.single_vehicle_s
    assert all(a.routes.values()), "three vehicles share the work"


def test_each_route_fits_its_own_pack():
    pois = grid(40, spacing_m=80)
    small = start("small", endurance_s=400.0)
    starts = [start("big", endurance_s=1800.0), small, start("low", near(*HOME, 5), charge=35.0)]
    a = allocate(starts, pois, time_limit_s=1)
    for s in starts:
        assert a.estimates_s[s.name] <= s.budget_s + 1e-6, s.name
    assert s.budget_s == pytest.approx(0.15 * 900)
    assert sorted(i for r in a.routes.values() for i in r) == list(range(len(pois)))


def test_a_poi_no_pack_reaches_is_refused_naming_the_nearest_vehicles_shortfall():
    pois = grid(5)
    far = destination(*HOME, 90.0, 5000.0)
    pois.append(Poi(far[0], far[1], name="tower", where="work.csv:7"))
    starts = [start("alpha"), start("bravo", destination(*HOME, 90.0, 1500.0))]
    a = allocate(starts, pois, time_limit_s=0.5)
    assert [i for i, _ in a.uncovered] == [5]
    reason = a.uncovered[0][1]
    assert "PoI 6 'tower' (work.csv:7)" in reason and "the nearest, bravo" in reason
    assert "% of its pack" in reason and "less the 20 % reserve" in reason
    assert 5 not in [i for r in a.routes.values() for i in r]


def test_multi_depot_each_vehicle_takes_the_work_near_its_home():
    west, east = HOME, destination(*HOME, 90.0, 3000.0)
    pois = grid(8, west, east_m=50) + grid(8, east, east_m=50)
    a = allocate([start("west", west), start("east", east)], pois, time_limit_s=1)
    assert sorted(a.routes["west"]) == list(range(8)) and sorted(a.routes["east"]) == list(range(8, 16))


def test_in_flight_a_vehicle_keeps_its_own_pois_and_they_count_against_its_charge():
    pois = grid(12)
    mine = grid(6, destination(*HOME, 0.0, 400.0))
    flying = VehicleStart("alpha", *destination(*HOME, 0.0, 300.0), HOME, FlightModel(), 60.0, 20.0, 40.0,
                          airborne=True, keep=tuple(mine))
    a = allocate([flying, start("bravo", near(*HOME, 4))], pois, time_limit_s=1)
    assert sorted(i for r in a.routes.values() for i in r) == list(range(12))
    assert a.estimates_s["alpha"] <= flying.budget_s
    alone = min(flying.flight_s(order) for order in itertools.permutations(mine))
    assert a.estimates_s["alpha"] >= alone - 1e-6  # its own PoIs are in its estimate


def test_distance_flies_less_than_makespan_and_makespan_lands_sooner():
    pois = grid(20)
    starts = [start("alpha"), start("bravo", near(*HOME, 3))]
    by_span = allocate(starts, pois, "makespan", time_limit_s=1)
    by_metres = allocate(starts, pois, "distance", time_limit_s=1)
    assert sum(by_metres.distances_m.values()) <= sum(by_span.distances_m.values()) + 1
    assert by_span.makespan_s <= by_metres.makespan_s + 1e-6


def test_bad_calls_are_refused():
    with pytest.raises(ValueError, match="no vehicle"):
        allocate([], grid(2))
    with pytest.raises(ValueError, match="objective 'fastest'"):
        allocate([start("a")], grid(2), "fastest")
    with pytest.raises(ValueError, match="names must differ"):
        allocate([start("a"), start("a")], grid(2))


def test_without_ortools_it_says_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ortools", None)
    monkeypatch.setitem(sys.modules, "ortools.constraint_solver", None)
    with pytest.raises(ImportError, match=r"bt-exec\[fleet\]"):
        allocate([start("a")], grid(2))


def test_a_start_from_planroutes_parameters():
    params = RouteParameters(altitude_m=45.0, endurance_min=20.0, battery_reserve_pct=25.0, end="land",
                             hold_s=3.0, cruise_speed_mps=8.0)
    s = VehicleStart.planned("alpha", HOME, HOME, params, charge_pct=80.0)
    assert (s.altitude_m, s.model.endurance_s, s.reserve_pct, s.closed, s.hold_s, s.model.cruise_mps) == \
        (45.0, 1200.0, 25.0, False, 3.0, 8.0)
    assert s.budget_s == pytest.approx(0.55 * 1200)


def test_end_land_routes_are_open_and_estimated_as_planroute_estimates_them():
    pois = grid(12)
    starts = [VehicleStart(name, *at, at, FlightModel(), altitude_m=alt, closed=False, hold_s=2.0)
              for name, at, alt in (("alpha", HOME, 40.0), ("bravo", near(*HOME, 3), 45.0))]
    a = allocate(starts, pois, time_limit_s=0.5)
    assert sorted(i for r in a.routes.values() for i in r) == list(range(12))
    for s in starts:
        route = [pois[i] for i in a.routes[s.name]]
        stops = [Stop(p.lat, p.lon, s.altitude_m, 2.0) for p in route]
        assert a.estimates_s[s.name] == pytest.approx(estimate_flight_s((s.lat, s.lon), stops, False, s.model),
                                                      abs=0.01)


def test_a_search_cut_short_still_flies_the_first_routes(monkeypatch):
    """On a loaded machine the search may get almost no CPU: then its solution can be the one that drops every
    PoI (the disjunctions allow it). The first routes, each within its pack, are flown then, not nothing."""
    from ortools.constraint_solver import pywrapcp

    def dropping_everything(model, *args):
        return model.ReadAssignmentFromRoutes([[] for _ in range(model.vehicles())], True)

    monkeypatch.setattr(pywrapcp.RoutingModel, "SolveFromAssignmentWithParameters", dropping_everything)
    monkeypatch.setattr(pywrapcp.RoutingModel, "SolveWithParameters", dropping_everything)
    pois = grid(10)
    starts = [start("alpha"), start("bravo", near(*HOME, 10.0)), start("charlie", near(*HOME, 20.0))]
    got = allocate(starts, pois, time_limit_s=0.2)
    assert not got.uncovered
    assert sorted(itertools.chain(*got.routes.values())) == list(range(10))
    for s in starts:
        assert got.estimates_s[s.name] <= s.budget_s


def limited(s, max_distance_m):
    import dataclasses

    from executive.mission.fence import Geofence
    from executive.mission.limits import Limits
    return dataclasses.replace(s, limits=Limits(s.altitude_m, 120.0, max_distance_m, Geofence()))


def test_each_vehicle_flies_only_within_its_own_max_distance_m():
    from executive.mission.geodesy import distance_m
    pois = grid(25)  # 100 to 340 m east of home
    short = limited(start("short"), 200.0)
    starts = [short, limited(start("long", near(*HOME, 3)), 800.0)]
    a = allocate(starts, pois, time_limit_s=0.5)
    assert sorted(i for r in a.routes.values() for i in r) == list(range(25)) and not a.uncovered
    assert a.routes["short"], "it takes the near ones"
    assert all(distance_m(*HOME, pois[i].lat, pois[i].lon) <= 200.0 for i in a.routes["short"])


def test_a_poi_beyond_every_vehicles_max_distance_m_is_refused_naming_it_and_the_nearest():
    pois = grid(4)
    far = destination(*HOME, 90.0, 900.0)
    pois.append(Poi(far[0], far[1], name="mast", where="work.csv:5"))
    starts = [limited(start("alpha"), 800.0), limited(start("bravo", near(*HOME, 3)), 800.0)]
    a = allocate(starts, pois, time_limit_s=0.5)
    assert [i for i, _ in a.uncovered] == [4]
    reason = a.uncovered[0][1]
    assert reason.startswith("PoI 5 'mast' (work.csv:5): no vehicle's limits allow it; the nearest, ")
    assert "beyond max_distance_m 800 m" in reason
    assert 4 not in [i for r in a.routes.values() for i in r]


def test_in_flight_a_survivor_is_given_only_what_its_max_distance_m_allows():
    from executive.mission.geodesy import distance_m
    pois = grid(9)
    flying = limited(VehicleStart("near", *destination(*HOME, 90.0, 150.0), HOME, FlightModel(), 80.0, 20.0,
                                  40.0, airborne=True), 250.0)
    other = limited(VehicleStart("far", *destination(*HOME, 90.0, 120.0), near(*HOME, 3), FlightModel(), 80.0,
                                 20.0, 45.0, airborne=True), 800.0)
    a = allocate([flying, other], pois, time_limit_s=0.3)
    assert sorted(i for r in a.routes.values() for i in r) == list(range(9))
    assert all(distance_m(*HOME, pois[i].lat, pois[i].lon) <= 250.0 for i in a.routes["near"])


def test_the_first_routes_are_evened_out_within_each_budget_and_limit():
    import time

    import numpy as np

    from executive.fleet.allocation import Arcs, _route_s
    from executive.fleet.tour_split import balanced
    from executive.mission.route.solver import distance_matrix
    pois = grid(24)
    starts = [start("alpha"), start("bravo", near(*HOME, 3)), start("charlie", near(*HOME, 6))]
    points = [(s.lat, s.lon) for s in starts] + [s.home for s in starts] + [(p.lat, p.lon) for p in pois]
    metres = np.asarray(distance_matrix(points), dtype=float)
    arcs = [Arcs(s, v, 3, pois, metres, {}) for v, s in enumerate(starts)]
    lopsided = [list(range(24)), [], []]
    never = {5, 6, 7}  # charlie's limits bar these
    budgets = [720.0, 720.0, 200.0]
    got = balanced(lopsided, budgets, arcs, lambda i, w: not (w == 2 and i in never), time.monotonic() + 5)
    assert sorted(i for r in got for i in r) == list(range(24))
    spans = [_route_s(a, r) for a, r in zip(arcs, got)]
    assert max(spans) < 0.6 * _route_s(arcs[0], lopsided[0])  # the work spread over all three
    assert all(r for r in got) and spans[2] <= 200.0 and not never & set(got[2])


def test_a_poi_a_search_cut_short_left_out_goes_where_it_fits(monkeypatch):
    # A fleet campaign's seed 1, mission 1 (stepped clock, one solution): three of a drop-out's PoIs called
    # "no vehicle has the charge" beside a survivor with 150 s to spare for each.
    from executive.fleet import allocation as module
    pois = grid(6)
    starts = [start("alpha"), start("bravo", near(*HOME, 3), altitude=45)]
    cut = lambda *args, **kwargs: [[0, 1, 2], [3]]  # noqa: E731 - what the search returned: PoIs 5 and 6 left out
    monkeypatch.setattr(module, "_solve", cut)
    a = allocate(starts, pois, time_limit_s=1)
    assert sorted(i for route in a.routes.values() for i in route) == list(range(6)) and not a.uncovered
    for s in starts:
        assert a.estimates_s[s.name] <= s.budget_s
    # Where no pack has room, it stays uncovered, with the reason: at 136 s a pack, PoI 5 goes to bravo (116 s),
    # and PoI 6 fits nowhere.
    tight = [start("alpha", endurance_s=170.0), start("bravo", near(*HOME, 3), endurance_s=170.0, altitude=45)]
    full = allocate(tight, pois, time_limit_s=1)
    placed = sorted(i for route in full.routes.values() for i in route)
    assert 4 in full.routes["bravo"] and placed == [0, 1, 2, 3, 4], full.routes
    assert [i for i, _ in full.uncovered] == [5] and "no vehicle has the charge" in full.uncovered[0][1]
    for s in tight:
        assert full.estimates_s[s.name] <= s.budget_s


@pytest.mark.parametrize("closed", [True, False])
def test_on_a_transit_layer_the_arcs_add_up_to_planroutes_estimate_of_the_route(closed):
    """A vehicle on its 50 m layer (transit_layer) over PoIs at 40 m, some of them along a run (in_run), some on
    the layer: the solver's arcs, summed over a route, are its flight_s (PlanRoute's estimate of the same stops:
    the climb to the layer over the PoI it leaves, the leg, the descent over the next)."""
    import dataclasses

    import numpy as np

    from executive.fleet.allocation import Arcs
    from executive.mission.route.solver import distance_matrix
    pois = grid(6)
    pois = [dataclasses.replace(p, alt=None if k == 3 else 40.0, in_run=k in (1, 2, 5), hold_s=2.0 * (k % 2))
            for k, p in enumerate(pois)]
    s = dataclasses.replace(start("charlie", near(*HOME, 6), altitude=50.0), transit_layer=True, closed=closed)
    metres = np.asarray(distance_matrix([(s.lat, s.lon), s.home, *((p.lat, p.lon) for p in pois)]), dtype=float)
    arcs = Arcs(s, 0, 1, pois, metres)
    for order in ([0, 1, 2, 3, 4, 5], [4, 3, 0, 1, 2, 5], [1, 5]):
        summed = arcs.out[order[0]] + sum(arcs.between[a, b] for a, b in itertools.pairwise(order)) \
            + arcs.back[order[-1]]
        assert summed == pytest.approx(s.flight_s([pois[i] for i in order]), abs=1e-6), order
    plain = dataclasses.replace(s, transit_layer=False)
    assert s.flight_s(pois) > plain.flight_s(pois) + 3 * 10 / 1.5  # three descents of 10 m, at least
