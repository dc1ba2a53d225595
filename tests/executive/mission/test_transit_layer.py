"""Legs on a fleet vehicle's transit layer (BuildParameters.transit_layer): over the PoI at altitude_m, then down to
it; a survey's runs stay at the survey's altitude; the campaign's rule tells those waypoints from the PoIs."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.campaign.invariants import poi_waypoints
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.survey import Survey
from executive.mission.survey.area import Area
from executive.mission.types import Poi

START = (-30.0720, -51.1200)
WP = mavlink.MAV_CMD_NAV_WAYPOINT


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return (START[0] + north / 111_195.0, START[1] + metres / (111_195.0 * math.cos(math.radians(START[0]))))


def _rows(plan):
    return [(it.command, it.x, it.y, it.z) for it in plan.items]


def test_off_the_pois_are_flown_at_their_own_altitude_as_before():
    pois = [Poi(*_east(100), alt=40.0), Poi(*_east(200), alt=40.0)]
    plan = build_mission(pois, BuildParameters(altitude_m=45.0), "ardupilot", START)
    assert [it.z for it in plan.items if it.command == WP][1:] == [40.0, 40.0] and plan.transit_seqs == ()


def test_each_leg_to_a_poi_off_the_layer_climbs_over_the_last_and_comes_down_over_the_next():
    a, b = Poi(*_east(100), alt=40.0, hold_s=3.0), Poi(*_east(200), alt=40.0)
    plan = build_mission([a, b], BuildParameters(altitude_m=45.0, transit_layer=True), "ardupilot", START)
    rows = _rows(plan)
    assert rows[1][0] == mavlink.MAV_CMD_NAV_TAKEOFF and rows[1][3] == 45.0
    (_, ax, ay, _), (_, bx, by, _) = rows[3], rows[6]  # the PoIs' own waypoints (MISSION_ITEM_INT degE7)
    assert rows[2:9] == [(WP, ax, ay, 45.0), (WP, ax, ay, 40.0),  # over a on the layer, then down to a
                         (WP, ax, ay, 45.0), (WP, bx, by, 45.0), (WP, bx, by, 40.0),  # up, across, down to b
                         (WP, bx, by, 45.0),  # up to the layer again, as the estimate counts it
                         (mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0)]
    assert plan.poi_seqs == (3, 6) and plan.transit_seqs == (2, 4, 5, 7) and set(plan.transit_seqs) <= set(
        plan.detour_seqs)
    assert plan.items[3].param1 == 3.0 and plan.items[2].param1 == 0.0  # the hold is the PoI's, not the transit's
    assert plan.end_seq == 8 and plan.built_with.transit_layer


def test_from_a_poi_off_the_layer_to_one_on_it_the_climb_is_over_the_first():
    pois = [Poi(*_east(100), alt=40.0), Poi(*_east(200))]  # the second at altitude_m: the layer
    plan = build_mission(pois, BuildParameters(altitude_m=45.0, transit_layer=True), "px4", START)
    rows = _rows(plan)
    assert plan.transit_seqs == (1, 3) and plan.poi_seqs == (2, 4)
    assert rows[3][1:] == (*rows[2][1:3], 45.0) and rows[4][3] == 45.0  # up over the first, across on the layer
    items = {seq: (it.command, it.x, it.y, it.z) for seq, it in enumerate(plan.items)}
    assert poi_waypoints(items) == [2, 4]


def test_a_poi_on_the_layer_or_without_an_altitude_needs_no_climb_nor_descent():
    pois = [Poi(*_east(100)), Poi(*_east(200), alt=45.2), Poi(*_east(300), alt=40.0)]
    plan = build_mission(pois, BuildParameters(altitude_m=45.0, transit_layer=True), "px4", START)
    # PX4: no home slot. take-off 0, PoIs 1 and 2 on the layer, then over the third and down to it.
    assert plan.poi_seqs == (1, 2, 4) and plan.transit_seqs == (3, 5)  # 5: the climb before the RTL
    assert [it.z for it in plan.items[1:6]] == [45.0, 45.2, 45.0, 40.0, 45.0]


def test_a_surveys_runs_stay_at_its_altitude_and_only_its_first_point_is_reached_from_the_layer():
    area = (_east(50, 50), _east(150, 50), _east(150, -50), _east(50, -50))
    grid = Survey(Area(area, "test area"), 40.0, 25.0, None, photos="none").pois()
    assert not grid[0].in_run and all(p.in_run for p in grid[1:])
    plan = build_mission(grid, BuildParameters(altitude_m=50.0, transit_layer=True), "ardupilot", START)
    assert plan.transit_seqs == (2, plan.end_seq - 1)  # over the first point, every point at 40 m, then up
    assert [plan.items[s].z for s in plan.poi_seqs] == [40.0] * len(grid)


def test_the_campaigns_rule_finds_the_pois_among_the_transit_waypoints():
    a, b = Poi(*_east(100), alt=40.0), Poi(*_east(200), alt=40.0)
    plan = build_mission([a, b, Poi(*_east(300))], BuildParameters(altitude_m=45.0, transit_layer=True),
                         "ardupilot", START)
    items = {seq: (it.command, it.x, it.y, it.z) for seq, it in enumerate(plan.items)}
    assert poi_waypoints(items) == list(plan.poi_seqs)
    plain = build_mission([a, b], BuildParameters(altitude_m=45.0), "ardupilot", START)
    assert poi_waypoints({seq: (it.command, it.x, it.y, it.z) for seq, it in enumerate(plain.items)}) == list(
        plain.poi_seqs)



def test_a_run_joined_out_of_its_order_is_flown_on_the_layer_where_the_plan_leaves_it():
    # Fleet campaign seed 7, mission 391: alpha's share began at a run's first point (0), the planner began at the
    # far end of its second run (3, the leg to it marked as along the run): from the take-off alpha came down
    # to the survey's 40 m on the way there, across charlie's band, and met charlie at 0.4 m.
    from executive.mission.route.estimate import RouteParameters, plan_pois
    from executive.mission.route.flown import in_flight_order
    run = [Poi(*_east(300), alt=40.0), Poi(*_east(400), alt=40.0, in_run=True),  # run 1, east
           Poi(*_east(400, 35), alt=40.0), Poi(*_east(300, 35), alt=40.0, in_run=True)]  # run 2, back west
    assert [p.in_run for p in in_flight_order(run, [3, 2, 0, 1])] == [False, True, False, True]  # 3-2: backwards
    assert [p.in_run for p in in_flight_order(run, [0, 1, 2, 3])] == [False, True, False, True]
    params = RouteParameters(altitude_m=45.0, transit_layer=True)
    ordered, route = plan_pois(run, START, params)
    assert ordered[0].in_run is False, route.order
    plan = build_mission(ordered, BuildParameters(altitude_m=45.0, transit_layer=True), "ardupilot", START)
    first = plan.poi_seqs[0]
    assert plan.items[first - 1].z == 45.0 and first - 1 in plan.transit_seqs  # over the first PoI on the layer
