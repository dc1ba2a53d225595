"""A survey area split over a fleet: bands of whole transects that cover the area, never overlap, and fly about
equally long."""

import dataclasses
import itertools

import pytest
import yaml

from behaviours import leaf_registry
from executive.cli.main import main
from executive.fleet.allocation import VehicleStart
from executive.fleet.area_split import across, bands, clip, part_survey, shoelace_m2
from executive.fleet.file import load_fleet
from executive.fleet.planning import plan_fleet
from executive.flight.mission_file import load_mission
from executive.mission.route.estimate import FlightModel
from executive.mission.survey import Survey
from executive.mission.survey.area import Area
from executive.mission.survey.grid import to_plane
from tests.conftest import ROOT

HOME = (-30.0720, -51.1200)
# About 600 x 450 m east of home, not a rectangle (a slanted east edge).
AREA = ((-30.0722, -51.1195), (-30.0722, -51.1133), (-30.0762, -51.1140), (-30.0762, -51.1195))
TOLERANCE = 0.15  # of the longest: bands are cut between whole transects (about 10 here each), then re-laid


def survey(angle=0.0):
    return Survey(Area(AREA, "test area"), altitude_m=40.0, spacing_m=20.0, trigger_m=None, angle_deg=angle,
                  photos="none")


def starts(n):
    return [VehicleStart(f"v{k}", HOME[0], HOME[1] + 0.00003 * k, (HOME[0], HOME[1] + 0.00003 * k),
                         FlightModel(endurance_s=3600), altitude_m=40 + 5 * k) for k in range(n)]


def plane(polygon):
    lat0, lon0 = AREA[0]
    return [to_plane(lat, lon, lat0, lon0) for lat, lon in polygon]


@pytest.mark.parametrize("n, angle", [(2, 0.0), (3, 0.0), (3, 30.0), (4, 90.0)])
def test_the_parts_cover_the_area_without_overlap_and_fly_about_equally_long(n, angle):
    s = survey(angle)
    vehicles = starts(n)
    parts, _ = bands(s, vehicles)
    assert all(parts)
    whole = shoelace_m2(plane(AREA))
    assert sum(shoelace_m2(plane(p)) for p in parts) == pytest.approx(whole, rel=1e-6)
    normal = across(angle)
    spans = []
    for p in parts:
        at = [x * normal[0] + y * normal[1] for x, y in plane(p)]
        spans.append((min(at), max(at)))
    for (a_lo, a_hi), (b_lo, b_hi) in itertools.combinations(spans, 2):
        assert a_hi <= b_lo + 1e-6 or b_hi <= a_lo + 1e-6, (spans, "bands overlap")
    times = []
    for vehicle, part in zip(vehicles, parts):
        grid = Survey(Area(tuple(part), "part"), 40.0, 20.0, None, angle, photos="none").pois()
        times.append(vehicle.flight_s(grid))
    assert (max(times) - min(times)) / max(times) <= TOLERANCE, times


def test_a_fleet_survey_is_planned_in_bands_and_each_vehicle_grids_its_own(tmp_path, capsys):
    fleet = load_fleet(ROOT / "missions" / "fleet-grid.yaml", leaf_registry())
    plan = plan_fleet(fleet)
    assert not plan.uncovered and set(plan.areas) == {"alpha", "bravo", "charlie"}
    assert plan.allocation.makespan_s < plan.allocation.single_vehicle_s
    for vehicle in fleet.vehicles:
        path = tmp_path / f"{vehicle.name}.yaml"
        path.write_text(yaml.safe_dump(plan.document(vehicle), sort_keys=False))
        mission = load_mission(path, leaf_registry())
        assert mission.pois.survey is not None and mission.pois.survey.trigger_m == fleet.work.survey.trigger_m
        grid = mission.pois.read()
        assert [(p.lat, p.lon) for p in grid] == [(p.lat, p.lon) for p in plan.shares[vehicle.name]]
        assert any(p.trigger_m for p in grid)  # the camera's trigger is the survey's, in each part
        assert main(["check", str(path)]) == 0, capsys.readouterr().err
    assert main(["plan", str(ROOT / "missions" / "fleet-grid.yaml")]) == 0


@pytest.mark.parametrize("n, angle, spacing", [(3, 0.0, 20.0), (3, 48.0, 44.4), (4, 30.0, 17.0), (3, 101.0, 26.0)])
def test_each_bands_transects_are_the_whole_areas(n, angle, spacing):
    # Laid from each band's own extent (QGC's way), transects either side of a cut were 0 to 2 spacings apart:
    # seed 7, mission 53, two vehicles at the survey's altitude flew neighbouring bands' transects 11.6 m apart
    # with a spacing of 44.4 m. On the whole area's transects, a band's are some of the whole grid's.
    s = dataclasses.replace(survey(angle), spacing_m=spacing)
    whole = s.pois()
    normal = across(angle)

    def offsets(grid):  # each transect's place across, from its entry point
        return sorted({round(sum(a * b for a, b in zip(plane([(p.lat, p.lon)])[0], normal)), 1)
                       for p in grid if p.name and p.name.endswith("entry")})

    lines = offsets(whole)
    parts, _ = bands(s, starts(n))
    laid = []
    for k, part in enumerate(parts):
        grid = part_survey(s, part, k + 1).pois()
        for x in offsets(grid):
            assert any(abs(x - w) < 0.2 for w in lines), (x, lines)
        laid += offsets(grid)
    assert len(laid) == len(set(laid))  # no transect flown by two bands
    # Every transect of the whole grid flown by one band; one along the area's very edge (it crosses the area
    # along its border) may fall to neither.
    missing = [w for w in lines if not any(abs(x - w) < 0.2 for x in laid)]
    assert all(w in (lines[0], lines[-1]) for w in missing) and len(missing) <= 1, (missing, lines)
    gaps = [b - a for a, b in itertools.pairwise(sorted(laid))]
    assert min(gaps) == pytest.approx(spacing, abs=0.3), gaps


def test_packs_too_small_for_the_whole_survey_leave_part_of_it_uncovered():
    s = survey()
    small = [VehicleStart(f"v{k}", HOME[0], HOME[1], HOME, FlightModel(endurance_s=400)) for k in range(2)]
    parts, _ = bands(s, small)
    covered = sum(shoelace_m2(plane(p)) for p in parts if p)
    assert 0 < covered < shoelace_m2(plane(AREA))


def test_clip_keeps_the_band():
    square = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
    assert shoelace_m2(clip(square, (1.0, 0.0), 2.0, 5.0)) == pytest.approx(30.0)
    assert clip(square, (1.0, 0.0), 20.0, 30.0) == []
