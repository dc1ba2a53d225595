"""A bare area for `show` and `plan` (described; its survey grid previewed with the defaults said), a plan
exported as KML for Google Earth (read back with bt-exec's own KML reader), and decimal-comma CSVs."""

from __future__ import annotations

import json

import pytest

from executive.cli.main import main
from executive.mission.files import kml, read_mission_file
from tests.conftest import ROOT

FIELD = ROOT / "missions" / "field.kml"


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_show_of_a_bare_area_describes_it(capsys):
    code, out, err = _run(capsys, "show", str(FIELD))
    assert code == 0, err
    assert f"{FIELD}: area of 4 vertices, 12,519 m² (1.25 ha), perimeter 450 m" in out
    assert "  1  -30.0724000 -51.1195000" in out and "bt-exec plan" in out
    code, out, _ = _run(capsys, "show", str(FIELD), "--json")
    shown = json.loads(out)["area"]
    assert code == 0 and len(shown["vertices"]) == 4
    assert shown["area_m2"] == pytest.approx(125 * 100, rel=0.01)  # 0.0013 deg of longitude by 0.0009 of latitude
    assert shown["perimeter_m"] == pytest.approx(2 * (125.1 + 100.1), rel=0.01)


def test_a_kml_with_a_polygon_and_a_broken_point_is_still_refused(capsys, tmp_path):
    bad = tmp_path / "bad.kml"
    bad.write_text(FIELD.read_text().replace("</Document>", "<Placemark><Point><coordinates>x</coordinates>"
                                                           "</Point></Placemark></Document>"))
    code, _, err = _run(capsys, "show", str(bad))
    assert code == 2 and "coordinates 'x'" in err


def test_plan_of_a_bare_area_previews_its_survey_grid_saying_the_defaults(capsys, tmp_path):
    code, out, err = _run(capsys, "plan", str(FIELD), "--json")
    assert code == 0, err
    planned = json.loads(out)
    assert "7 transects at 0 deg, 20.0 m apart at 40 m; no photos; 28 points" in planned["survey"]
    assert any("a preview with altitude_m 40, spacing_m 20, photos none" in n for n in planned["notes"])
    roles = [it["role"] for it in planned["items"]]
    assert roles[:2] == ["home", "take-off"] and roles[-1] == "end" and len(roles) == 31
    assert all(it["alt"] == 40 for it in planned["items"][1:-1])
    code, out, _ = _run(capsys, "plan", str(FIELD), "--survey", "altitude_m=60", "--survey", "spacing_m=25",
                        "--json")
    planned = json.loads(out)
    assert code == 0 and "25.0 m apart at 60 m" in planned["survey"]
    assert not any("a preview with altitude_m" in n for n in planned["notes"])
    assert any("a preview with photos none" in n for n in planned["notes"])
    code, _, err = _run(capsys, "plan", str(FIELD), "--survey", "spacing_m=wide")
    assert code == 2 and "--survey spacing_m: a number from 1 to 10000, not 'wide'" in err
    code, _, err = _run(capsys, "plan", str(FIELD), "--survey", "height=3")
    assert code == 2 and "--survey 'height=3': expected KEY=VALUE, KEY one of altitude_m" in err
    code, _, err = _run(capsys, "plan", str(ROOT / "missions" / "grid.yaml"), "--survey", "spacing_m=3")
    assert code == 2 and "--survey is for a bare area" in err


FENCED = """name: fenced
tree: {tree}
pois: {{file: {pois}, format: float64}}
connection: {{url: /dev/ttyAMA0}}
parameters: {{altitude_m: 40, end: rtl, max_distance_m: 800, max_altitude_m: 120}}
fence:
  zones:
    - exclusion: {{center: [-30.0735, -51.1190], radius_m: 25}}
    - exclusion: [[-30.0745, -51.1170], [-30.0750, -51.1170], [-30.0750, -51.1160], [-30.0745, -51.1160]]
rally:
  - [-30.0729, -51.1215, 30]
"""


def test_plan_exports_kml_that_the_kml_reader_reads_back(capsys, tmp_path):
    mission = tmp_path / "fenced.yaml"
    mission.write_text(FENCED.format(tree=ROOT / "trees" / "survey.yaml", pois=ROOT / "missions" / "path.poi"))
    out = tmp_path / "review.kml"
    code, planned, err = _run(capsys, "plan", str(mission), "--home=-30.0720,-51.1200", "-o", str(out), "--json")
    assert code == 0, err
    planned = json.loads(planned)
    text = out.read_text()
    assert text.startswith('<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2">')
    # Read back as PoIs: the plan's PoIs in flight order, at their altitude above home.
    document = read_mission_file(out)
    poi_items = [it for it in planned["items"] if it["role"].startswith("PoI ")]
    assert [(round(p.lat, 7), round(p.lon, 7), p.alt) for p in document.pois] == [
        (round(it["lat"], 7), round(it["lon"], 7), 40.0) for it in poi_items]
    assert [p.name for p in document.pois] == [f"PoI {n}" for n in range(1, 11)]
    assert any("its route, home, fence zones and rally points (5 Placemarks) left out" in n for n in document.notes)
    # The placemarks as the reader parses them: the route with every located item, at relative altitudes.
    marks = {m.name: m for m in kml._parse(text, str(out))}
    route = marks["route"].geometries[0]
    assert route.kind == "LineString" and route.altitude_mode == "relativeToGround"
    path = kml._positions(*route.coordinates[0], str(out))
    assert (path[0][0], path[0][1], path[0][2]) == (-51.12, -30.072, 0.0)  # home, on the ground
    assert path[-1][:3] == (-51.12, -30.072, 0.0) and max(p[2] for p in path) == 40.0  # RTL: down at home
    detour = [it for it in planned["items"] if it["role"].startswith("detour")]
    assert len(path) == len(planned["items"]) + 1 and detour  # home, take-off climb... the RTL's descent
    # The fence zones as polygons (the circle as 72 sides) and the rally point.
    polygons = kml.read_polygons(out, text)
    assert [len(v) for v, _ in polygons] == [73, 5]
    assert marks["exclusion circle of 25 m"].geometries[0].kind == "Polygon"
    assert marks["rally point 1"].geometries[0].kind == "Point"
    from executive.mission.geodesy import distance_m
    assert all(distance_m(-30.0735, -51.1190, lat, lon) == pytest.approx(25, abs=0.2) for lat, lon in polygons[0][0])


def test_plan_of_a_bare_area_exports_kml_too(capsys, tmp_path):
    out = tmp_path / "grid.kml"
    code, _, err = _run(capsys, "plan", str(FIELD), "-o", str(out))
    assert code == 0, err
    assert len(read_mission_file(out).pois) == 28


def test_a_decimal_comma_csv_is_read(tmp_path):
    f = tmp_path / "pontos.csv"
    f.write_text("lat;lon;alt;nome\n-30,0724;-51,1200;40;a\n-30,0733;-51,1194;1.250,5;b\n-30.0740;-51,1190;;c\n")
    document = read_mission_file(f)
    assert [(p.lat, p.lon, p.alt) for p in document.pois] == [(-30.0724, -51.12, 40.0), (-30.0733, -51.1194, 1250.5),
                                                             (-30.074, -51.119, None)]
    assert any("decimal commas (as '-30,0724' at" in n for n in document.notes)
    tabbed = tmp_path / "tab.csv"
    tabbed.write_text("lat\tlon\n-30,0724\t-51,1200\n")
    assert read_mission_file(tabbed).pois[0].lat == -30.0724


def test_a_decimal_comma_csv_with_an_ambiguous_point_is_refused_with_its_line(tmp_path):
    from executive.schema.yaml_source import Problems
    f = tmp_path / "pontos.csv"
    f.write_text("lat;lon;alt\n-30,0724;-51,1200;40\n-30,0733;-51,1194;1.200\n")
    with pytest.raises(Problems, match=r"pontos.csv:3: alt '1.200' is ambiguous: this file writes decimal commas "
                                       r"\('-30,0724' at .*pontos.csv:2\).*Write 1,200 for the decimal, or 1200"):
        read_mission_file(f)
    comma = tmp_path / "comma.csv"  # a comma delimiter: a comma is never a decimal
    comma.write_text('lat,lon\n"-30,0724","-51,1200"\n')
    with pytest.raises(Problems, match=r"comma.csv:2: lat '-30,0724' is not a number"):
        read_mission_file(comma)
