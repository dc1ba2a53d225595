"""One rule for a PoI wherever it comes from (executive.mission.limits): the mission file's, PlanRoute's, and an
added PoI's in flight (executive.mission.changes.replan) give the same reason, as ``bt-exec check`` says it."""

from __future__ import annotations

import math

import pytest

from executive.mission.builder import BuildParameters, build_mission
from executive.mission.changes import initial, replan
from executive.mission.fence import FenceShape, Geofence
from executive.mission.limits import Limits, first_problem, poi_problems, takeoff_problem
from executive.mission.progress import Progress
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.types import Poi
from tests.fakes import HOME, Autopilot

ZONE = FenceShape(False, center=(HOME[0] + 300 / 111_195.0, HOME[1]), radius_m=50.0, where="m.yaml:12:18")
FENCE = Geofence((ZONE,), max_distance_m=800.0, max_altitude_m=120.0)
LIMITS = Limits.of(FENCE, altitude_m=40.0)


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north / 111_195.0, HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


def test_a_poi_beyond_the_radius_above_the_ceiling_or_in_a_zone_gets_checks_reason():
    far = Poi(*_east(-831), where="api")
    assert poi_problems(far, 11, LIMITS, HOME) == [
        f"PoI 11 at {far.lat:.7f}, {far.lon:.7f} is 831 m from home, beyond max_distance_m 800 m"]
    high = Poi(*_east(100, -50), alt=150.0, name="mast")
    assert poi_problems(high, 12, LIMITS, HOME) == [
        "PoI 12 'mast': altitude 150 m is above the geofence ceiling max_altitude_m 120 m"]
    inside = Poi(*ZONE.center)
    assert poi_problems(inside, 13, LIMITS, HOME) == [
        f"PoI 13 at {inside.lat:.7f}, {inside.lon:.7f} is inside the exclusion circle of 50 m at m.yaml:12:18"]
    assert poi_problems(Poi(*_east(100, -50)), 14, LIMITS, HOME) == []
    # The mission's altitude is the one a PoI without its own is held to.
    assert poi_problems(Poi(*_east(100)), 1, Limits.of(FENCE, altitude_m=150.0), HOME)[0].endswith(
        "above the geofence ceiling max_altitude_m 120 m")


def test_an_inclusion_zone_and_the_nearer_radius():
    keep_in = Geofence((FenceShape(True, center=HOME, radius_m=200.0, where="m.yaml:9:7"),))
    out = Poi(*_east(300))
    assert first_problem([out], Limits.of(keep_in), HOME) == (
        f"PoI 1 at {out.lat:.7f}, {out.lon:.7f} is outside the inclusion circle of 200 m at m.yaml:9:7")
    # The route planner's own max_distance_m, nearer than the fence's, holds.
    assert Limits.of(FENCE, max_distance_m=250.0).max_distance_m == 250.0
    assert Limits.of(Geofence(), max_distance_m=0.0).max_distance_m is None


def test_first_problem_names_the_file_line_and_the_pois_own_number():
    pois = [Poi(*_east(100), where="p.csv:2"), Poi(*_east(900), where="p.csv:3")]
    assert first_problem(pois, LIMITS, HOME).startswith("p.csv:3: PoI 2 at ")
    assert first_problem(pois, LIMITS, HOME, numbers=[7, 8], located=False).startswith("PoI 8 at ")


def test_a_take_off_point_inside_an_exclusion_zone_or_outside_an_inclusion_zone():
    assert takeoff_problem(ZONE.center, FENCE) == (
        f"the take-off point is inside the exclusion circle of 50 m at m.yaml:12:18 "
        f"({ZONE.center[0]:.7f}, {ZONE.center[1]:.7f})")
    keep_in = Geofence((FenceShape(True, vertices=(_east(100, 100), _east(200, 100), _east(200, 200)),
                                   where="m.yaml:9:7"),))
    assert takeoff_problem(HOME, keep_in).startswith(
        "the take-off point is outside the inclusion polygon of 3 vertices at m.yaml:9:7")
    assert takeoff_problem(HOME, FENCE) is None


def _flying() -> tuple:
    pois = [Poi(*_east(100 * k, -50)) for k in range(1, 4)]
    params = RouteParameters(altitude_m=40, max_distance_m=800)
    ordered, route = plan_pois(pois, HOME, params, home=HOME)
    plan = build_mission(ordered, BuildParameters(altitude_m=40), Autopilot.ARDUPILOT, HOME, HOME)
    return initial(plan, ordered, route, None), plan, params


@pytest.mark.parametrize(("poi", "said"), [
    (Poi(*_east(-831), where="api"), "PoI 4 at {lat:.7f}, {lon:.7f} is 831 m from home, beyond max_distance_m 800 m"),
    (Poi(*_east(100, -50), alt=150.0, where="api"),
     "PoI 4: altitude 150 m is above the geofence ceiling max_altitude_m 120 m"),
    (Poi(*ZONE.center, where="api"),
     "PoI 4 at {lat:.7f}, {lon:.7f} is inside the exclusion circle of 50 m at m.yaml:12:18"),
])
def test_replan_refuses_an_added_poi_outside_the_fence_with_checks_reason(poi, said):
    changes, plan, params = _flying()
    with pytest.raises(ValueError) as refused:
        replan(changes, plan, Progress(0, 3, None), add=(poi,), position=_east(50, -50), home=HOME,
               autopilot=Autopilot.ARDUPILOT, charge_pct=90.0, zones=FENCE.shapes, max_added=5,
               route_parameters=params, fence=FENCE)
    assert str(refused.value) == said.format(lat=poi.lat, lon=poi.lon)


def test_replan_takes_an_added_poi_inside_the_fence():
    changes, plan, params = _flying()
    new = replan(changes, plan, Progress(0, 3, None), add=(Poi(*_east(150, -150), alt=100.0, where="api"),),
                 position=_east(50, -50), home=HOME, autopilot=Autopilot.ARDUPILOT, charge_pct=90.0,
                 zones=FENCE.shapes, max_added=5, route_parameters=params, fence=FENCE)
    assert new.changes.added == (4,) and sorted(new.changes.ids) == [1, 2, 3, 4]
