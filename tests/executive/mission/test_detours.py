"""Legs around fence zones (executive.mission.route.detours): hand-checked detours, and a property test that no
planned leg crosses an exclusion zone grown by the margin, or leaves an inclusion zone shrunk by it."""

from __future__ import annotations

import math
from itertools import pairwise

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from executive.mission.builder import BuildParameters, build_mission
from executive.mission.fence import FenceShape
from executive.mission.geodesy import distance_m
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.types import Poi

pytest.importorskip("shapely")

START = (-30.0720, -51.1200)
FIELD = FenceShape(True, ((-30.060, -51.130), (-30.080, -51.130), (-30.080, -51.100), (-30.060, -51.100)))
PARAMS = RouteParameters(altitude_m=30)


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return (START[0] + north / 111_195.0, START[1] + metres / (111_195.0 * math.cos(math.radians(START[0]))))


def test_a_leg_through_a_circle_goes_round_it_at_the_margin():
    circle = FenceShape(False, center=_east(250), radius_m=60)
    poi = Poi(*_east(500))
    _ordered, route = plan_pois([poi], START, PARAMS, zones=(circle, FIELD), home=START)
    out, back = route.detours  # there, and the same way home
    assert out and back
    for lat, lon in out + back:
        d = distance_m(*circle.center, lat, lon)
        assert 65.0 <= d <= 72.0, d  # the margin (5 m), the clearance (1 m), a polygon's corner
    # Round it, not through it: longer than straight (500 m each way), shorter than a wide berth.
    assert 1000.0 < route.length_m < 1060.0, route.length_m


def test_a_clear_leg_flies_straight():
    far_away = FenceShape(False, center=_east(0, north=500), radius_m=30)
    _ordered, route = plan_pois([Poi(*_east(300)), Poi(*_east(300, north=-200))], START, PARAMS,
                               zones=(far_away, FIELD), home=START)
    assert route.detours == () and route.summary()["detour_points"] == 0


def test_the_detour_points_are_waypoints_of_their_own_between_the_pois():
    circle = FenceShape(False, center=_east(250), radius_m=60)
    pois, route = plan_pois([Poi(*_east(500))], START, PARAMS, zones=(circle, FIELD), home=START)
    plan = build_mission(pois, BuildParameters(altitude_m=30), None, START, START, route.detours)
    out, _back = route.detours
    take_off = 0
    assert plan.detour_seqs == tuple(range(take_off + 1, take_off + 1 + len(out))) + tuple(
        range(plan.poi_seqs[0] + 1, plan.end_seq))
    assert plan.poi_seqs == (take_off + 1 + len(out),)
    assert [(round(plan.items[s].lat_deg, 7), round(plan.items[s].lon_deg, 7)) for s in plan.detour_seqs[:len(out)]] \
        == [(round(a, 7), round(b, 7)) for a, b in out]


def test_a_poi_within_the_margin_of_a_zone_is_refused_by_name():
    circle = FenceShape(False, center=_east(250), radius_m=60)
    with pytest.raises(ValueError, match=r"PoI 1 at .* is within fence_margin_m 5 m of a fence zone's edge"):
        plan_pois([Poi(*_east(313))], START, PARAMS, zones=(circle,), home=START)


def test_the_order_is_planned_over_the_detour_lengths():
    # A wall between the start and PoI A: straight, A is nearest; around the wall, B is.
    wall = FenceShape(False, (_east(80, 150), _east(120, 150), _east(120, -150), _east(80, -150)))
    a, b = Poi(*_east(160)), Poi(*_east(-150, 40))
    ordered, route = plan_pois([a, b], START, RouteParameters(altitude_m=30, end="land"), zones=(wall, FIELD),
                               home=START)
    assert ordered[0] is b, route


def _crosses(leg: tuple[tuple[float, float], tuple[float, float]], zone: FenceShape, margin_m: float) -> bool:
    """Does the straight leg come nearer than margin_m (less a decimetre) to the zone?"""
    from shapely.geometry import LineString, Point, Polygon

    from executive.mission.fence import local_xy
    o = leg[0]
    line = LineString([local_xy(*p, *o) for p in leg])
    if zone.kind == "circle":
        area = Point(local_xy(*zone.center, *o)).buffer(zone.radius_m, quad_segs=64)
    else:
        area = Polygon([local_xy(*v, *o) for v in zone.vertices])
    return bool(line.distance(area) < margin_m - 0.1)


# derandomize: the same examples on every run (a CI run must not pass or fail by the draw). The first circle
# sits astride the leg from the start to the first PoI, so most examples need a detour round it.
@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.floats(-700, 700), st.floats(-700, 700), st.floats(15, 80)), min_size=0, max_size=3),
       st.lists(st.tuples(st.floats(-800, 800), st.floats(-800, 800)), min_size=2, max_size=8),
       st.floats(0.3, 0.7), st.floats(-10, 10), st.floats(15, 80),
       st.sampled_from(["rtl", "land"]))
def test_no_planned_leg_crosses_a_zone_grown_by_the_margin(circles, points, along, aside, radius, end):
    (x0, y0) = points[0]
    circles = [(x0 * along + aside, y0 * along - aside, radius)] + circles
    zones = tuple(FenceShape(False, center=_east(x, y), radius_m=r) for x, y, r in circles)
    pois = [Poi(*_east(x, y)) for x, y in points]
    try:
        ordered, route = plan_pois(pois, START, RouteParameters(altitude_m=30, end=end), zones=zones + (FIELD,),
                                   home=START)
    except ValueError as exc:  # a point in a zone (or its margin), or walled in: refused, and said why
        assert any(said in str(exc) for said in ("fence_margin_m", "no leg from", "is inside the exclusion",
                                                 "is outside the inclusion")), exc
        return
    stops = [START]
    detours = route.detours or ((),) * (len(ordered) + (end == "rtl"))
    for leg, poi in enumerate(ordered):
        stops += list(detours[leg]) + [(poi.lat, poi.lon)]
    if end == "rtl":
        stops += list(detours[-1]) + [START]
    for leg in pairwise(stops):
        for zone in zones:
            assert not _crosses(leg, zone, 5.0), (leg, zone)
    DETOURED.append(bool(route.detours))


DETOURED: list[bool] = []


def test_the_property_test_met_detours():
    """Not a vacuous pass: some of the examples above went round a zone (pytest runs this after them)."""
    if DETOURED:
        assert sum(DETOURED) >= len(DETOURED) // 4, f"{sum(DETOURED)} of {len(DETOURED)} planned examples detoured"


def test_the_farthest_return_is_to_the_nearest_landing_place():
    far = Poi(*_east(600))
    _, alone = plan_pois([far], START, PARAMS)
    assert 590 < alone.farthest_return_m < 610
    _, with_rally = plan_pois([far], START, PARAMS, landings=[_east(550)])
    assert with_rally.farthest_return_m < 60 and with_rally.summary()["farthest_return_m"] < 60
