"""A survey's transects added in flight (a fleet's drop-out): flown in their own order with their camera
triggers (``ordered``, ``trigger_m``), after the PoIs left; a survey's own PoIs keep their order through a change."""

from __future__ import annotations

import dataclasses
import math

import pytest

from executive.api.fields import BadField, parse_poi
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.changes import initial, replan
from executive.mission.progress import Progress
from executive.mission.route.estimate import RouteParameters, plan_pois
from executive.mission.types import Poi
from executive.tree.requests import RequestInbox, RequestKind
from tests.fakes import HOME, Autopilot

TRIGG_DIST = 206  # MAV_CMD_DO_SET_CAM_TRIGG_DIST


def _east(metres: float, north: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north / 111_195.0, HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


def lawnmower(east_m: float, n: int, trigger: float = 12.0) -> list[Poi]:
    """n transects north-south, 20 m apart from ``east_m``: entry and exit each, camera on at the first point
    and off at the last (a survey's ``trigger_in_turnaround``)."""
    out = []
    for k in range(n):
        ends = [(-100.0, "entry"), (100.0, "exit")] if k % 2 == 0 else [(100.0, "entry"), (-100.0, "exit")]
        for north, kind in ends:
            out.append(Poi(*_east(east_m + 20 * k, north), alt=40.0, name=f"transect {k + 1} {kind}"))
    out[0] = Poi(out[0].lat, out[0].lon, alt=40.0, name=out[0].name, trigger_m=trigger)
    out[-1] = Poi(out[-1].lat, out[-1].lon, alt=40.0, name=out[-1].name, trigger_m=0.0)
    return out


def flying(pois: list[Poi], keep_order: bool) -> tuple:
    params = RouteParameters(altitude_m=40, max_distance_m=2000, endurance_min=60)
    ordered, route = plan_pois(pois, HOME, params, keep_order=keep_order, home=HOME)
    plan = build_mission(ordered, BuildParameters(altitude_m=40), Autopilot.ARDUPILOT, HOME, HOME)
    return initial(plan, ordered, route, None), plan, params


def test_transects_added_in_order_fly_after_the_pois_left_with_their_camera_triggers():
    own = [Poi(*_east(60 * k, 200.0)) for k in range(1, 4)]
    changes, plan, params = flying(own, keep_order=False)
    block = lawnmower(300.0, 3)
    new = replan(changes, plan, Progress(0, 3, None), add=tuple(block), position=_east(30, 150), home=HOME,
                 autopilot=Autopilot.ARDUPILOT, charge_pct=90.0, route_parameters=params, max_added=20,
                 ordered=True)
    assert set(new.changes.ids[:3]) == {1, 2, 3}  # its own first
    assert list(new.changes.ids[3:]) == list(range(4, 4 + len(block)))  # the block, in its own order, after
    triggers = [it.param1 for it in new.plan.items if it.command == TRIGG_DIST]
    assert triggers == [12.0, 0.0]  # the camera on at the first transect's entry, off after the last's exit
    on = next(k for k, it in enumerate(new.plan.items) if it.command == TRIGG_DIST)
    assert new.plan.items[on - 1].lat_deg == pytest.approx(block[0].lat)


def test_without_ordered_the_same_pois_are_planned_shortest_first_as_before():
    own = [Poi(*_east(60 * k, 200.0)) for k in range(1, 4)]
    changes, plan, params = flying(own, keep_order=False)
    block = lawnmower(300.0, 3)
    new = replan(changes, plan, Progress(0, 3, None), add=tuple(block), position=_east(30, 150), home=HOME,
                 autopilot=Autopilot.ARDUPILOT, charge_pct=90.0, route_parameters=params, max_added=20)
    assert list(new.changes.ids[3:]) != list(range(4, 4 + len(block)))


def test_a_surveys_own_transects_keep_their_order_through_a_change():
    own = lawnmower(100.0, 3)
    changes, plan, params = flying(own, keep_order=True)
    new = replan(changes, plan, Progress(0, 6, None), add=(Poi(*_east(90, 0)),), position=_east(100, -100),
                 home=HOME, autopilot=Autopilot.ARDUPILOT, charge_pct=90.0, route_parameters=params, max_added=20,
                 keep_order=True)
    assert list(new.changes.ids) == [1, 2, 3, 4, 5, 6, 7]
    assert [it.param1 for it in new.plan.items if it.command == TRIGG_DIST] == [12.0, 0.0]


def test_the_api_takes_a_pois_trigger_and_an_ordered_request():
    poi = parse_poi({"lat": -30.07, "lon": -51.11, "trigger_m": 12.5})
    assert poi.trigger_m == 12.5 and poi.where == "api"
    with pytest.raises(BadField, match="trigger_m"):
        parse_poi({"lat": -30.07, "lon": -51.11, "trigger_m": -1})
    req = RequestInbox().submit(RequestKind.ADD_POIS, pois=(poi,), ordered=True)
    assert req.ordered and req.describe() == "add 1 PoI in order"


def test_a_band_handed_to_a_vehicle_on_another_layer_is_reached_on_its_layer_and_flown_at_the_surveys():
    # A fleet's survivor on its 50 m layer (transit_layer) takes a band surveyed at 40 m: the leg there goes over
    # the band's first point at 50 m and down; along the run (in_run) every point at 40 m, no climb between.
    own = [dataclasses.replace(p, in_run=k > 0) for k, p in enumerate(lawnmower(100.0, 2))]
    params = RouteParameters(altitude_m=50, max_distance_m=2000, endurance_min=60)
    ordered, route = plan_pois(own, HOME, params, keep_order=True, home=HOME)
    plan = build_mission(ordered, BuildParameters(altitude_m=50, transit_layer=True), Autopilot.ARDUPILOT, HOME,
                         HOME)
    assert [plan.items[s].z for s in plan.transit_seqs] == [50.0, 50.0]  # over its first point; up before RTL
    block = [dataclasses.replace(p, in_run=k > 0) for k, p in enumerate(lawnmower(300.0, 2))]
    new = replan(initial(plan, ordered, route, None), plan, Progress(1, 4, None, (), (1,)), add=tuple(block),
                 position=_east(100, 0), home=HOME, autopilot=Autopilot.ARDUPILOT, charge_pct=90.0,
                 route_parameters=params, max_added=20, keep_order=True, ordered=True)
    items = new.plan.items
    # From mid-run (the own run's second point next, in_run): not lifted; then up over the own run's last point,
    # across on the layer, down over the band's first point.
    assert [items[s].z for s in new.plan.poi_seqs] == [40.0] * 7
    first_block = new.plan.poi_seqs[3]
    assert [(items[s].z, round(items[s].lat_deg, 6)) for s in new.plan.transit_seqs] == [
        (50.0, round(own[-1].lat, 6)), (50.0, round(block[0].lat, 6)), (50.0, round(block[-1].lat, 6))]
    assert new.plan.transit_seqs[1] == first_block - 1 and new.plan.transit_seqs[0] > new.plan.poi_seqs[2]
    assert new.plan.transit_seqs[-1] == new.plan.end_seq - 1  # up to the layer before the RTL


def test_the_api_takes_a_pois_place_in_a_run():
    assert parse_poi({"lat": -30.07, "lon": -51.11, "in_run": True}).in_run
    assert not parse_poi({"lat": -30.07, "lon": -51.11}).in_run
    with pytest.raises(BadField, match="in_run"):
        parse_poi({"lat": -30.07, "lon": -51.11, "in_run": 1})
