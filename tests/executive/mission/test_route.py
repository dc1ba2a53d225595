"""Route planning: exact up to 12 PoIs (held to brute force), a heuristic beyond, geodesic distances."""

import itertools
import random

import pytest

from executive.mission.route.estimate import FlightModel, Stop, battery_shortfall, estimate_flight_s
from executive.mission.route.solver import (
    EXACT_MAX,
    RoutePlan,
    distance_matrix,
    held_karp,
    improve,
    plan_route,
    route_length,
)

START = (-30.0732, -51.1178)


def _points(n, seed, spread=0.02):
    r = random.Random(seed)
    return [(START[0] + r.uniform(-spread, spread), START[1] + r.uniform(-spread, spread)) for _ in range(n)]


def test_distances_are_wgs84_geodesics():
    d = distance_matrix([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)])
    # One degree along a meridian from the equator and along the equator on WGS84 (Karney).
    assert d[0][1] == pytest.approx(110574.389, abs=0.01)
    assert d[0][2] == pytest.approx(111319.491, abs=0.01)
    assert d[1][0] == d[0][1] and d[0][0] == 0


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("n", [2, 5, 8])
def test_held_karp_is_the_brute_force_optimum(n, closed):
    pts = _points(n, n)
    d = distance_matrix([START, *pts])
    best = min(route_length(d, p, closed) for p in itertools.permutations(range(n)))
    got = held_karp(d, closed)
    assert sorted(got) == list(range(n))
    assert route_length(d, got, closed) == pytest.approx(best, rel=1e-12)


def test_best_is_exact_up_to_twelve_and_beats_nearest():
    pts = _points(EXACT_MAX, 7)
    best = plan_route(START, pts, "best")
    nearest = plan_route(START, pts, "nearest")
    assert best.length_m <= nearest.length_m + 1e-6 and sorted(best.order) == list(range(EXACT_MAX))


def test_as_given_and_its_length():
    pts = [(START[0], START[1] + 0.01), (START[0], START[1] + 0.02)]
    plan = plan_route(START, pts, "as-given", closed=False)
    assert plan.order == (0, 1)
    d = distance_matrix([START, *pts])
    assert plan.length_m == pytest.approx(d[0][1] + d[1][2])


@pytest.mark.parametrize("closed", [True, False])
def test_the_heuristic_returns_a_permutation_no_longer_than_its_start(closed):
    pts = _points(60, 3)
    d = distance_matrix([START, *pts])
    first = list(range(60))
    got = improve(d, first, closed, kicks=200, points=[START, *pts])
    assert sorted(got) == first
    assert route_length(d, got, closed) < route_length(d, first, closed)


def test_the_heuristic_finds_the_optimum_of_a_small_instance():
    pts = _points(12, 11)
    d = distance_matrix([START, *pts])
    exact = route_length(d, held_karp(d, True), True)
    got = improve(d, list(range(12)), True, points=[START, *pts])
    assert route_length(d, got, True) == pytest.approx(exact, rel=1e-9)


def test_the_heuristic_is_deterministic():
    pts = _points(40, 5)
    assert plan_route(START, pts).order == plan_route(START, pts).order


def test_open_route_ends_away_from_home():
    # In a line east of home: the open route goes out and stops at the far end.
    pts = [(START[0], START[1] + 0.001 * k) for k in (5, 1, 3, 2, 4)] * 3
    pts = [(lat + 1e-5 * i, lon) for i, (lat, lon) in enumerate(pts)]
    plan = plan_route(START, pts, "best", closed=False)
    lons = [pts[i][1] for i in plan.order]
    assert lons[0] == min(lons) and lons[-1] == max(lons)


def test_unknown_method_and_no_pois():
    with pytest.raises(ValueError, match="not one of"):
        plan_route(START, [START], "fastest")
    with pytest.raises(ValueError, match="no PoIs"):
        plan_route(START, [])


def test_flight_estimate_climb_legs_holds_return_descent():
    model = FlightModel(cruise_mps=10, climb_mps=2, descent_mps=1, endurance_s=600)
    east = (START[0], START[1] + 0.01)
    leg = distance_matrix([START, east])[0][1]
    t = estimate_flight_s(START, [Stop(*east, alt_m=40, hold_s=5)], True, model)
    assert t == pytest.approx(40 / 2 + leg / 10 + 5 + leg / 10 + 40 / 1, rel=1e-9)
    # a steep climb between two close PoIs takes the climb time, not the cruise time
    t2 = estimate_flight_s(START, [Stop(*START, alt_m=10), Stop(*START, alt_m=50)], False, model)
    assert t2 == pytest.approx(10 / 2 + 40 / 2 + 50 / 1)
    assert model.battery_pct(300) == 50


def test_battery_shortfall_gives_the_numbers():
    route = RoutePlan((0,), 3000.0, True, "best", 600.0, 66.7)
    assert battery_shortfall(route, 90.0, 20.0) is None
    msg = battery_shortfall(route, 80.0, 20.0)
    assert "needs about 67 %" in msg and "80 % left less the 20 % reserve is 60 %" in msg and "10.0 min" in msg


def test_a_closed_best_route_comes_out_the_same_way_from_starts_a_few_centimetres_apart():
    # A restart in the air plans again from home where the first run planned from the position: both ways
    # round a closed tour are as long, and which came out hung on those centimetres (PX4 SITL, path.poi).
    import itertools

    from executive.mission.files import read_mission_file
    from executive.mission.route.solver import plan_route
    from tests.conftest import ROOT
    pois = [(p.lat, p.lon) for p in read_mission_file(ROOT / "missions" / "path.poi").pois]
    orders = {plan_route((-30.0722 + dy, -51.1200 + dx), pois, "best", closed=True).order
              for dy, dx in itertools.product((-2e-6, -1e-6, 0.0, 1e-6, 2e-6), repeat=2)}
    assert len(orders) == 1, orders


def test_planar_nearest_order_is_the_brute_force_nearest_neighbour_walk():
    from executive.mission.route import planar
    pts = [START, *_points(300, 5, spread=0.05)]
    xs, ys = planar.project(pts)
    order, here, left = [], 0, set(range(1, len(pts)))
    while left:
        here = min(left, key=lambda j: (((xs[here] - xs[j]) ** 2 + (ys[here] - ys[j]) ** 2) ** 0.5, j))
        left.remove(here)
        order.append(here)
    assert planar.nearest_order(xs, ys) == order


def test_planar_neighbour_lists_hold_the_nearest_and_each_quadrants_nearest():
    from executive.mission.route import planar
    pts = [START, *_points(600, 6)]
    xs, ys = planar.project(pts)
    near = planar.neighbour_lists(xs, ys, 8, closed=True)
    for i in (0, 17, 599):
        d = {j: ((xs[i] - xs[j]) ** 2 + (ys[i] - ys[j]) ** 2) ** 0.5 for j in range(len(pts)) if j != i}
        ranked = sorted(d, key=d.get)
        assert set(ranked[:8]) <= set(near[i]) and near[i] == sorted(near[i], key=d.get)
        for east in (True, False):
            for north in (True, False):
                side = [j for j in ranked if (xs[j] >= xs[i]) == east and (ys[j] >= ys[i]) == north]
                assert set(side[:2]) <= set(near[i])
    assert planar.neighbour_lists(xs, ys, 8, closed=False)[0][0] == len(pts)  # the open route's dummy, beside start


@pytest.mark.slow
@pytest.mark.parametrize("closed", [True, False])
def test_a_route_over_more_pois_than_a_matrix_holds_is_planned_without_one(closed, monkeypatch):
    from executive.mission.route import solver
    monkeypatch.setattr(solver, "distance_matrix", None)  # beyond DENSE_MAX no n x n matrix is made
    pts = _points(solver.DENSE_MAX + 200, 7, spread=0.05)
    best = plan_route(START, pts, "best", closed=closed)
    nearest = plan_route(START, pts, "nearest", closed=closed)
    assert sorted(best.order) == list(range(len(pts))) == sorted(nearest.order)
    assert best.length_m < 0.95 * nearest.length_m  # 2-opt and Or-opt improved the nearest-neighbour walk
    from pyproj import Geod
    nodes = [START] + [pts[i] for i in best.order] + ([START] if closed else [])
    legs = [Geod(ellps="WGS84").inv(a[1], a[0], b[1], b[0])[2] for a, b in itertools.pairwise(nodes)]
    assert best.length_m == pytest.approx(sum(legs), rel=1e-9)  # the WGS84 geodesic length, as a matrix gives


def test_more_pois_than_a_route_is_planned_over_is_refused_before_any_work():
    from executive.mission.route.solver import MAX_POIS
    with pytest.raises(ValueError, match=f"{MAX_POIS + 1} PoIs: more than a route is planned over"):
        plan_route(START, [START] * (MAX_POIS + 1))
