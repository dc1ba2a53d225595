"""A survey's area and altitude held to what can be flown (issue 31, items 14 and 18): one error for a survey above
the ceiling, at the mission's line; a polygon that crosses itself refused by its crossing edges; a warning for
transects that span a concave notch of the area."""

from __future__ import annotations

import pytest

from executive.cli.main import main
from executive.mission.survey.area import checked, self_crossing
from executive.mission.survey.grid import at_distance, lay
from executive.schema.yaml_source import SchemaError
from tests.conftest import ROOT

ORIGIN = (-30.0722, -51.1200)


def _mission(tmp_path, area: str, altitude: str = "40", params: str = "") -> str:
    path = tmp_path / "m.yaml"
    path.write_text(f"name: s\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois:\n  survey:\n    area: {area}\n"
                    f"    altitude_m: {altitude}\n    spacing_m: 20\n    trigger_distance_m: 10\n"
                    f"parameters: {{altitude_m: 40, max_distance_m: 0{params}}}\n")
    return str(path)


def _east_south(east: float, south: float) -> tuple[float, float]:
    return at_distance(at_distance(ORIGIN, east, 90), south, 180)


def _ring(*points: tuple[float, float]) -> str:
    return "[" + ", ".join(f"[{lat:.7f}, {lon:.7f}]" for lat, lon in (_east_south(*p) for p in points)) + "]"


def test_a_survey_above_the_ceiling_is_one_error_at_the_missions_altitude_line(tmp_path, capsys):
    mission = _mission(tmp_path, _ring((0, 0), (200, 0), (200, 150), (0, 150)), altitude="400",
                       params=", max_altitude_m: 120")
    assert main(["check", mission]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{mission}:6:17: survey: altitude 400 m is above the geofence ceiling max_altitude_m 120 m"], err


def test_a_bow_tie_area_is_refused_naming_its_crossing_edges(tmp_path, capsys):
    bow = _ring((0, 0), (100, 0), (0, 100), (100, 100))  # NW, NE, SW, SE: edges 2 and 4 cross
    mission = _mission(tmp_path, bow)
    assert main(["check", mission]) == 2
    err = capsys.readouterr().err
    assert (f"{mission}:5:11: the survey area crosses itself: edge 2 (vertex 2 to 3) crosses edge 4 (vertex 4 to "
            f"1); put its vertices in order around the area") in err, err
    ring = [_east_south(*p) for p in ((0, 0), (100, 0), (100, 100), (50, 20), (0, 100))]  # a notch, not crossing
    assert self_crossing(ring) is None
    figure_eight = [_east_south(*p) for p in ((0, 0), (100, 0), (100, 50), (0, 50), (0, 100), (50, 100), (50, -20))]
    assert self_crossing(figure_eight) == (1, 6)  # edge 6, vertex 6 to 7, runs back up across the first


def test_a_kml_bow_tie_names_its_line(tmp_path, capsys):
    lonlat = " ".join(f"{lon:.7f},{lat:.7f}" for lat, lon in
                      (_east_south(*p) for p in ((0, 0), (100, 0), (0, 100), (100, 100), (0, 0))))
    (tmp_path / "f.kml").write_text('<kml><Placemark><Polygon><outerBoundaryIs><LinearRing>\n<coordinates>\n'
                                    f'{lonlat}\n</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>'
                                    '</kml>\n')
    assert main(["check", _mission(tmp_path, "{file: f.kml}")]) == 2
    err = capsys.readouterr().err
    assert "f.kml:" in err and "edge 2 (vertex 2 to 3) crosses edge 4 (vertex 4 to 1)" in err, err


def test_a_vertex_given_twice_is_no_crossing():
    square = [_east_south(*p) for p in ((0, 0), (100, 0), (100, 0), (100, 100), (0, 100))]
    assert len(checked(square, "m.yaml:5").polygon) == 4
    with pytest.raises(SchemaError, match=r"edge 1 \(vertex 1 to 2\) crosses edge 3"):
        checked([_east_south(*p) for p in ((0, 0), (100, 100), (100, 0), (0, 100))], "m.yaml:5")


def test_transects_across_a_concave_notch_are_warned_of_and_still_flown(tmp_path, capsys):
    # A U open to the south: 200 m wide, its notch 100 m wide and 120 m deep. East-west transects (angle 90)
    # over the notch's 120 m run from one arm to the other, 100 m over ground outside the area.
    u = ((0, 0), (50, 0), (50, 120), (150, 120), (150, 0), (200, 0), (200, 200), (0, 200))
    mission = _mission(tmp_path, _ring(*u))
    (tmp_path / "m.yaml").write_text((tmp_path / "m.yaml").read_text().replace("spacing_m: 20",
                                                                               "spacing_m: 20\n    angle_deg: 90"))
    assert main(["check", mission]) == 0
    out = capsys.readouterr().out
    assert "transects cross a concave notch of the area and fly over ground outside it (transect 1: 100 m" in out, out
    assert "split the area into convex parts, or turn the transects (angle_deg) along the notch" in out
    # Along the notch (north-south) no transect spans it: no warning.
    (tmp_path / "m.yaml").write_text((tmp_path / "m.yaml").read_text().replace("angle_deg: 90", "angle_deg: 0"))
    assert main(["check", mission]) == 0
    assert "concave notch" not in capsys.readouterr().out
    _, outside = lay([_east_south(*p) for p in u], 20.0, 90.0)
    assert [round(m) for m in outside if m] == [100] * 5  # the 5 transects (20 m apart) across its 120 m


def test_a_convex_area_has_no_notch():
    _, outside = lay([_east_south(*p) for p in ((0, 0), (200, 0), (200, 150), (0, 150))], 20.0, 33.0)
    assert outside and not any(outside)
