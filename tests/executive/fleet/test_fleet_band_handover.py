"""A dropped vehicle's survey band handed to the survivors as survey work: runs of whole transects in the band's
order, each within a survivor's pack, the camera on at each run's start and off at its end."""

import dataclasses

from executive.fleet.allocation import VehicleStart
from executive.fleet.band_handover import band_allocation, transects, with_triggers
from executive.mission.route.estimate import FlightModel
from executive.mission.survey import Survey
from executive.mission.survey.area import Area

HOME = (-30.0720, -51.1200)
AREA = ((-30.0722, -51.1195), (-30.0722, -51.1160), (-30.0750, -51.1160), (-30.0750, -51.1195))


def survey(**more):
    return Survey(Area(AREA, "band"), altitude_m=40.0, spacing_m=20.0, trigger_m=12.0, angle_deg=0.0,
                  photos="distance", turnaround_m=10.0, **more)


def start(name, east=0.0, endurance_s=3600.0, charge=100.0, keep=()):
    at = (HOME[0], HOME[1] + 0.00001 * east)
    return VehicleStart(name, *at, at, FlightModel(endurance_s=endurance_s), charge, 20.0, 40.0, airborne=True,
                        keep=tuple(keep))


def test_the_rest_of_a_band_goes_whole_to_the_survivor_landing_soonest_in_its_order():
    grid = survey().pois()
    left = grid[9:]  # its first two transects and a bit flown
    a = band_allocation([start("busy", keep=grid[:20]), start("free", east=3)], left)
    assert a.routes["free"] == tuple(range(len(left))) and a.routes["busy"] == () and not a.uncovered


def test_a_band_no_pack_takes_whole_is_cut_between_transects_each_run_within_a_pack():
    grid = survey().pois()
    lines = transects(grid)
    assert len(lines) >= 6 and all(len(line) == 4 for line in lines)  # turnaround, entry, exit, turnaround
    whole = start("x").flight_s(grid)
    small = [start("a", endurance_s=0.75 * whole), start("b", east=3, endurance_s=0.75 * whole)]  # 60 % each
    a = band_allocation(small, grid)
    runs = [r for r in a.routes.values() if r]
    assert len(runs) == 2
    for s in small:
        assert a.estimates_s[s.name] <= s.budget_s
        route = a.routes[s.name]
        assert list(route) == sorted(route)  # in the band's order
        assert all(set(line) <= set(route) or not set(line) & set(route) for line in lines)  # whole transects
    placed = {i for r in runs for i in r}
    assert placed | {i for i, _ in a.uncovered} == set(range(len(grid)))


def test_the_camera_on_at_each_runs_first_point_and_off_at_its_last():
    s = survey()
    grid = s.pois()
    assert grid[0].trigger_m == 12.0 and grid[-1].trigger_m == 0.0
    flown = with_triggers([5, 6, 7, 8, 9, 14, 15, 16], grid, s)
    assert [p.trigger_m for p in flown] == [12.0, None, None, None, 0.0, 12.0, None, 0.0]
    # Photos off in the turnarounds: each entry switches it on, each exit off; a run starting at a turnaround
    # leaves it to its entry.
    t = survey(trigger_in_turnaround=False)
    grid = t.pois()
    flown = with_triggers([4, 5, 6, 7], grid, t)
    assert [p.trigger_m for p in flown] == [None, 12.0, 0.0, 0.0]
    # Without photos by distance, the points as they are, but the run's first reached from the layer.
    assert with_triggers([4, 5], grid, dataclasses.replace(t, photos="none")) == [
        dataclasses.replace(grid[4], in_run=False), grid[5]]


def test_the_run_folder_keeps_each_points_camera_trigger_for_an_attach():
    from executive.fleet.run_folder import poi_record
    from executive.mission.types import Poi
    grid = survey(trigger_in_turnaround=False).pois()
    assert [Poi(**poi_record(p)) for p in grid] == grid
    assert {Poi(**poi_record(p)).trigger_m for p in grid} == {None, 12.0, 0.0}
