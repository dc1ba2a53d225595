"""Survey grids, held to QGroundControl: its CameraCalc's numbers, and what its SurveyComplexItem tests check."""

import json
import math
from itertools import pairwise

import pytest

from executive.cli.main import main
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.survey.camera import Camera, footprint
from executive.mission.survey.grid import Entry, Kind, at_distance, azimuth_deg, sphere_distance_m, transects
from tests.conftest import ROOT

ORIGIN = (-30.0722, -51.1200)


def _square(edge=100.0):
    """QGC's test polygon: a square from the origin, east, south, west."""
    a = ORIGIN
    b = at_distance(a, edge, 90)
    c = at_distance(b, edge, 180)
    return [a, b, c, at_distance(c, edge, -90)]


def _clamp180(angle):
    if angle >= 0:
        return 0.0 if angle == 360 else angle - 180 if angle >= 180 else angle
    return angle + 360 if angle < -180 else angle + 180


def test_the_camera_gives_qgroundcontrols_footprint_spacing_and_trigger_distance():
    # A QGroundControl CameraCalc (a 4056 x 3040 sensor of 6.29 x 4.712 mm, 6 mm lens, 50 m, 70 % overlaps):
    # AdjustedFootprintSide 15.725000000000001, AdjustedFootprintFrontal 11.785996055226825,
    # ImageDensity 1.2923241288625904.
    f = footprint(Camera(6.29, 4.712, 4056, 3040, 6.0), 50.0, 70.0, 70.0)
    assert f.spacing_m == pytest.approx(15.725000000000001, abs=1e-9)
    assert f.trigger_m == pytest.approx(11.785996055226825, abs=1e-9)
    assert f.gsd_cm == pytest.approx(1.2923241288625904, abs=1e-12)
    portrait = footprint(Camera(6.29, 4.712, 4056, 3040, 6.0, landscape=False), 50.0, 70.0, 70.0)
    assert portrait.side_m < f.side_m and portrait.frontal_m > f.frontal_m  # the long side along the track


@pytest.mark.parametrize("angle", range(-360, 361, 7))
def test_the_first_transect_runs_at_the_grid_angle(angle):
    # QGC's _testGridAngle: the azimuth from the first entry to its exit is the grid angle (modulo 180).
    grid = transects(_square(), 49.0, float(angle))
    first = grid[0]
    az = azimuth_deg((first[0].lat, first[0].lon), (first[-1].lat, first[-1].lon))
    assert round(_clamp180(az)) % 180 == round(_clamp180(float(angle))) % 180


def test_a_100_m_square_at_49_m_spacing_is_two_transects_where_qgc_lays_them():
    # QGC's lines start 1050 m west of the box's centre (half its side plus 1 km) every 49 m: the two that
    # cross the square are 29 m and 78 m from its west edge.
    grid = transects(_square(), 49.0, 0.0)
    assert len(grid) == 2 and [p.kind for p in grid[0]] == [Kind.ENTRY, Kind.EXIT]
    west = ORIGIN[1]
    offsets = [sphere_distance_m((ORIGIN[0], west), (ORIGIN[0], t[0].lon)) for t in grid]
    assert offsets == pytest.approx([29.0, 78.0], abs=0.05)
    # Top left entry: the first transect from the north edge southwards, the second back north (lawn mower).
    assert grid[0][0].lat > grid[0][-1].lat and grid[1][0].lat < grid[1][-1].lat
    assert sphere_distance_m((grid[0][0].lat, grid[0][0].lon), (grid[0][-1].lat, grid[0][-1].lon)) == \
        pytest.approx(100.0, abs=0.1)


@pytest.mark.parametrize("angle", [-90, -30, 0, 45, 90, 170])
def test_each_entry_corner_starts_somewhere_else(angle):
    firsts = {(round(transects(_square(), 30.0, angle, entry)[0][0].lat, 7),
               round(transects(_square(), 30.0, angle, entry)[0][0].lon, 7)) for entry in Entry}
    assert len(firsts) == 4


def test_turnarounds_extend_each_transect_and_hover_points_lie_along_it():
    height = 100.0
    trigger = height / 3 + 1  # QGC's hover test: two interior points on each transect
    grid = transects(_square(), 49.0, 0.0, Entry.TOP_LEFT, turnaround_m=10.0, hover_every_m=trigger)
    for t in grid:
        assert [p.kind for p in t] == [Kind.TURNAROUND, Kind.ENTRY, Kind.HOVER, Kind.HOVER, Kind.EXIT, Kind.TURNAROUND]
        pts = [(p.lat, p.lon) for p in t]
        assert sphere_distance_m(pts[0], pts[1]) == pytest.approx(10.0, abs=0.01)
        assert sphere_distance_m(pts[4], pts[5]) == pytest.approx(10.0, abs=0.01)
        assert sphere_distance_m(pts[1], pts[2]) == pytest.approx(trigger, abs=0.01)
        heading = azimuth_deg(pts[0], pts[5])
        assert all(abs((azimuth_deg(a, b) - heading + 180) % 360 - 180) < 0.1 for a, b in pairwise(pts))


def test_a_polygon_too_small_for_two_transects_gets_one_through_its_centre():
    grid = transects(_square(20.0), 49.0, 0.0)
    assert len(grid) == 1
    centre_lon = (ORIGIN[1] + at_distance(ORIGIN, 20.0, 90)[1]) / 2
    assert grid[0][0].lon == pytest.approx(centre_lon, abs=1e-6)


def _survey_mission(tmp_path, survey, params="altitude_m: 40, max_distance_m: 0"):
    import yaml
    m = tmp_path / "m.yaml"
    m.write_text(yaml.safe_dump({"name": "s", "tree": str(ROOT / "trees" / "survey.yaml"),
                                 "pois": {"survey": survey}, "parameters": yaml.safe_load("{" + params + "}")}))
    return m


def _plan(capsys, mission, *extra):
    code = main(["plan", str(mission), "--json", "--home=-30.0722,-51.12", *extra])
    out = capsys.readouterr()
    assert code == 0, out.err
    return json.loads(out.out)


def test_photos_by_distance_switch_the_camera_on_at_the_first_point_and_off_after_the_last(tmp_path, capsys):
    square = [list(p) for p in _square()]
    plan = _plan(capsys, _survey_mission(tmp_path, {"area": square, "altitude_m": 40, "spacing_m": 49,
                                                    "trigger_distance_m": 12, "turnaround_m": 10}))
    items = plan["items"]
    triggers = [(i, it["params"][0]) for i, it in enumerate(items) if it["command"] == 206]
    waypoints = [i for i, it in enumerate(items) if it["command"] == 16 and it["role"] not in ("home",)]
    assert [t for _, t in triggers] == [12.0, 0.0]
    assert triggers[0][0] == waypoints[0] + 1 and triggers[1][0] == waypoints[-1] + 1
    assert plan["route"]["method"] == "as-given" and len(waypoints) == 8  # 2 transects of 4 points
    plan = _plan(capsys, _survey_mission(tmp_path, {"area": square, "altitude_m": 40, "spacing_m": 49,
                                                    "trigger_distance_m": 12, "turnaround_m": 10,
                                                    "trigger_in_turnaround": False}))
    assert [it["params"][0] for it in plan["items"] if it["command"] == 206] == [12.0, 0.0, 12.0, 0.0]


def test_photos_at_each_point_stop_and_photograph_along_each_transect(tmp_path, capsys):
    square = [list(p) for p in _square()]
    plan = _plan(capsys, _survey_mission(tmp_path, {"area": square, "altitude_m": 40, "spacing_m": 49,
                                                    "trigger_distance_m": 34.3, "photos": "each_point",
                                                    "turnaround_m": 0}), "--autopilot", "px4")
    items = plan["items"]
    photos = [i for i, it in enumerate(items) if it["command"] == 2000]
    assert len(photos) == 2 * 4  # entry, two stops, exit on each transect
    assert all(items[i - 1]["command"] == 16 and items[i - 1]["params"][0] == 2.0 for i in photos)
    assert not [it for it in items if it["command"] == 206]


def test_a_plans_survey_item_is_replanned_from_its_polygon_and_camera(tmp_path, capsys):
    poly = [list(p) for p in _square(150.0)]
    survey_item = {"type": "ComplexItem", "complexItemType": "survey", "version": 5, "angle": 90, "entryLocation": 0,
                   "polygon": poly, "TransectStyleComplexItem": {
                       "TurnAroundDistance": 5, "HoverAndCapture": False, "CameraTriggerInTurnAround": True,
                       "CameraCalc": {"CameraName": "Custom Camera", "DistanceToSurface": 50, "SensorWidth": 6.29,
                                      "SensorHeight": 4.712, "ImageWidth": 4056, "ImageHeight": 3040,
                                      "FocalLength": 6, "FrontalOverlap": 70, "SideOverlap": 70, "Landscape": True},
                       "Items": []}}
    (tmp_path / "area.plan").write_text(json.dumps({"fileType": "Plan", "version": 1, "groundStation": "QGC",
                                                    "mission": {"version": 2, "items": [survey_item]}}, indent=4))
    code = main(["check", str(_survey_mission(tmp_path, {"area": {"file": "area.plan"}}))])
    out = capsys.readouterr().out
    assert code == 0 and "15.7 m apart at 50 m" in out and "at 90 deg" in out and "a photo every 11.8 m" in out, out
    code = main(["check", str(_survey_mission(tmp_path, {"area": {"file": "area.plan"}, "angle_deg": 0}))])
    assert code == 0 and "at 0 deg" in capsys.readouterr().out  # the mission's own keys over the plan's


def test_the_shipped_grid_mission_lays_its_grid_over_the_kml_field(capsys):
    assert main(["check", str(ROOT / "missions" / "grid.yaml")]) == 0
    assert "7 transects at 0 deg, 18.0 m apart at 40 m" in capsys.readouterr().out


@pytest.mark.parametrize("survey, words", [
    ({"area": [[-30.07, -51.12], [-30.071, -51.12]], "altitude_m": 40, "spacing_m": 20},
     "a survey area needs at least 3 vertices, not 2"),
    ({"area": [[-30.07, -51.12], [-30.071, -51.12], [-30.071, -51.121]], "spacing_m": 20,
      "trigger_distance_m": 10}, "survey needs altitude_m"),
    ({"area": [[-30.07, -51.12], [-30.071, -51.12], [-30.071, -51.121]], "altitude_m": 40},
     "survey needs a camera (its footprint gives the spacing) or spacing_m"),
    ({"area": [[-30.07, -51.12], [-30.071, -51.12], [-30.071, -51.121]], "altitude_m": 40, "spacing_m": 20},
     "photos distance needs a camera or trigger_distance_m"),
    ({"area": [[-30.07, -51.12], [-30.071, -51.12], [-30.071, -51.121]], "altitude_m": 40, "spacing_m": 20,
      "trigger_distance_m": 10, "entry": "middle"}, "survey entry must be one of 'top_left'"),
    ({"area": {"file": "nowhere.kml"}, "altitude_m": 40, "spacing_m": 20},
     "survey area file nowhere.kml does not exist"),
    ({"area": [[-30.07, -51.12], [-30.071, -51.12], [-30.071, -51.121]], "altitude_m": 40, "spacing_m": 1,
      "trigger_distance_m": 10, "camera": {"sensor_width_mm": 13.2}}, "survey camera needs key 'sensor_height_mm'"),
])
def test_a_bad_survey_is_exit_2_naming_what_is_wrong(tmp_path, capsys, survey, words):
    assert main(["check", str(_survey_mission(tmp_path, survey))]) == 2
    err = capsys.readouterr().err
    assert words in err, err


def test_a_kml_polygon_with_a_bad_vertex_names_its_line(tmp_path, capsys):
    (tmp_path / "f.kml").write_text('<kml><Placemark><Polygon><outerBoundaryIs><LinearRing>\n<coordinates>\n'
                                    '-51.1,-30.0 -51.2,-30.0\n-51.2,x\n</coordinates></LinearRing></outerBoundaryIs>'
                                    '</Polygon></Placemark></kml>\n')
    assert main(["check", str(_survey_mission(tmp_path, {"area": {"file": "f.kml"}, "altitude_m": 40,
                                                         "spacing_m": 20, "trigger_distance_m": 10}))]) == 2
    assert f"{tmp_path / 'f.kml'}:4: coordinates '-51.2,x'" in capsys.readouterr().err


def test_the_grid_points_are_where_qgc_would_fly_them_on_the_plane():
    # Entries and exits lie on the polygon's edges (the cuts), within a centimetre.
    poly = _square(120.0)
    grid = transects(poly, 25.0, 30.0)
    lat0 = poly[0][0]
    for t in grid:
        for p in (t[0], t[-1]):
            d = min(_to_segment(p, a, b, lat0) for a, b in zip(poly, poly[1:] + poly[:1]))
            assert d < 0.01, d


def _to_segment(p, a, b, lat0):
    k = 111_195.0
    c = math.cos(math.radians(lat0))
    px, py = (p.lon - a[1]) * k * c, (p.lat - a[0]) * k
    bx, by = (b[1] - a[1]) * k * c, (b[0] - a[0]) * k
    t = max(0.0, min(1.0, (px * bx + py * by) / (bx * bx + by * by)))
    return math.hypot(px - t * bx, py - t * by)


def test_build_mission_turns_the_camera_on_and_off_where_the_pois_say():
    from executive.mission.types import Poi
    pois = [Poi(-30.07, -51.12, alt=40, trigger_m=12.0), Poi(-30.071, -51.12, alt=40),
            Poi(-30.072, -51.12, alt=40, trigger_m=0.0)]
    plan = build_mission(pois, BuildParameters(altitude_m=40), None, ORIGIN)
    cmds = [(it.command, it.param1, it.param3) for it in plan.items]
    assert cmds[plan.poi_seqs[0] + 1] == (206, 12.0, 1.0) and cmds[plan.poi_seqs[2] + 1] == (206, 0.0, 1.0)
