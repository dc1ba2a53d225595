"""Each format with files of our own: what loads, and what is refused with file:line and the format tried."""

import json
import math
import struct

import pytest

from executive.mission.files import read_mission_file, write_mission_file
from executive.mission.files.document import SourceItem
from executive.mission.types import Poi
from executive.schema.yaml_source import Problems

WPL = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30.0732\t-51.1178\t10\t1\n" \
      "1\t0\t3\t22\t0\t0\t0\t0\t-30.0732\t-51.1178\t40\t1\n" \
      "2\t0\t3\t16\t5\t0\t0\t0\t-30.0724\t-51.1194\t40\t1\n" \
      "3\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1\n"


def _write(tmp_path, name, content):
    p = tmp_path / name
    p.write_bytes(content if isinstance(content, bytes) else content.encode())
    return p


def _refused(path, fmt="auto"):
    with pytest.raises(Problems) as exc:
        read_mission_file(path, fmt)
    return str(exc.value)


# -- binary .poi -------------------------------------------------------------
def test_binary_float64_and_float32_are_told_apart(tmp_path):
    p64 = _write(tmp_path, "a.poi", struct.pack("<dddd", -30.1, -51.1, -30.2, -51.2))
    p32 = _write(tmp_path, "b.poi", struct.pack("<ffff", -30.1, -51.1, -30.2, -51.2))
    assert read_mission_file(p64).format == "float64"
    doc = read_mission_file(p32)
    assert doc.format == "float32" and doc.pois[1].lat == pytest.approx(-30.2, abs=1e-6)
    assert doc.pois[1].where.endswith("byte 8")


def test_a_text_file_is_never_read_as_binary_pairs(tmp_path):
    text = WPL + "# padding" + "#" * (16 - (len(WPL) + 9) % 16)
    assert len(text) % 16 == 0  # the size that once decoded as float64 PoIs near (1e-76, 1e-264)
    p = _write(tmp_path, "mission.poi", text)
    assert read_mission_file(p).format == "wpl"  # auto: read as what it is
    msg = _refused(p, "float64")
    assert "is text (wpl), not binary float64" in msg and msg.startswith(f"{p}:1: ")


def test_binary_that_is_no_coordinates_says_what_was_tried(tmp_path):
    p = _write(tmp_path, "x.poi", struct.pack("<dd", 1e-76, 1e-264))
    msg = _refused(p)
    assert "as float64:" in msg and "as float32:" in msg and "resolution" in msg


def test_a_poi_at_0_0_is_refused(tmp_path):
    p = _write(tmp_path, "z.poi", struct.pack("<dddd", -30.1, -51.1, 0.0, 0.0))
    assert "byte 16" in _refused(p, "float64") and "0, 0" in _refused(p, "float64")


def test_truncated_binary_names_the_byte(tmp_path):
    p = _write(tmp_path, "t.poi", struct.pack("<ddd", -30.1, -51.1, -30.2))
    assert "byte 16" in _refused(p, "float64")


# -- CSV -----------------------------------------------------------------------
def test_csv_with_optional_columns(tmp_path):
    p = _write(tmp_path, "p.csv", "# exported\nname,lat,lon,alt,hold_s,photo,notes\r\n"
                                  "tower,-30.07,-51.11,35,2,true,x\r\n\r\n gate , -30.08 , -51.12 ,,,,\r\n")
    doc = read_mission_file(p)
    assert doc.pois == (Poi(-30.07, -51.11, True, 35.0, 2.0, "tower"), Poi(-30.08, -51.12, name="gate"))
    assert doc.pois[1].where == f"{p}:5"
    assert any("'notes'" in n for n in doc.notes)


def test_csv_semicolons_and_gis_header_names(tmp_path):
    p = _write(tmp_path, "p.csv", "Latitude;Longitude\n-30.07;-51.11\n")
    assert read_mission_file(p).pois == (Poi(-30.07, -51.11),)


def test_csv_errors_name_every_bad_line(tmp_path):
    p = _write(tmp_path, "p.csv", "lat,lon\n-30.07,-51.11\n95,1\n-30.1,abc\n-30.1\n")
    msg = _refused(p)
    assert f"{p}:3: latitude 95.0 is outside" in msg and f"{p}:4: lon 'abc' is not a number" in msg
    assert f"{p}:5: 1 fields, the header has 2" in msg


def test_csv_without_lat_lon_header(tmp_path):
    p = _write(tmp_path, "p.csv", "x1,y1\n1,2\n")
    assert f"{p}:1: " in _refused(p) and "no lat and lon columns" in _refused(p)


# -- GeoJSON -------------------------------------------------------------------
def test_geojson_points_multipoints_and_line_vertices_in_order(tmp_path):
    doc = {"type": "FeatureCollection", "features": [
        {"type": "Feature", "properties": {"name": "mast", "alt": 30}, "geometry": {"type": "Point",
                                                                                   "coordinates": [-51.11, -30.07]}},
        {"type": "Feature", "properties": {}, "geometry": {"type": "MultiPoint",
                                                           "coordinates": [[-51.12, -30.08], [-51.13, -30.09]]}},
        {"type": "Feature", "properties": {"hold_s": 3}, "geometry": {
            "type": "LineString", "coordinates": [[-51.14, -30.10, 12.0], [-51.15, -30.11]]}},
    ]}
    p = _write(tmp_path, "p.geojson", json.dumps(doc, indent=2))
    got = read_mission_file(p)
    assert [(x.lat, x.lon) for x in got.pois] == [(-30.07, -51.11), (-30.08, -51.12), (-30.09, -51.13),
                                                  (-30.10, -51.14), (-30.11, -51.15)]
    assert got.pois[0].name == "mast" and got.pois[0].alt == 30 and got.pois[3].hold_s == 3
    assert any("third coordinate" in n for n in got.notes)
    assert got.pois[0].where.startswith(f"{p}:")


def test_geojson_polygon_is_refused_with_its_line(tmp_path):
    doc = {"type": "Feature", "properties": {}, "geometry": {"type": "Polygon", "coordinates": [[[0, 1]]]}}
    p = _write(tmp_path, "a.json", json.dumps(doc, indent=1))
    msg = _refused(p)
    assert "Polygon geometry" in msg and f"{p}:" in msg


# -- QGC WPL 110 ---------------------------------------------------------------
def test_wpl_messy_but_valid(tmp_path):
    messy = ("# saved by hand\n\nQGC WPL 110\r\n"
             "0  1  0  16  0 0 0 0  -30.0732  -51.1178  10  1\r\n"
             "# a comment between rows\n"
             "1\t0\t3\t16\t0.000000\t0\t0\t0\t -30.0724 \t-51.1194\t40.000000\t1")  # no final newline
    doc = read_mission_file(_write(tmp_path, "m.txt", messy))
    assert doc.home.lat == -30.0732 and len(doc.items) == 1 and doc.items[0].where.endswith(":6")


@pytest.mark.parametrize("row, words", [
    ("2\t0\t3\t16\t0\t0\t0\t0\t-30\t-51\t40\t1", "row index 2, expected 1"),
    ("1\t0\t3\t9999\t0\t0\t0\t0\t-30\t-51\t40\t1", "command 9999 is not a MAV_CMD"),
    ("1\t0\t99\t16\t0\t0\t0\t0\t-30\t-51\t40\t1", "frame 99 is not a MAV_FRAME"),
    ("1\t0\t3\t16\t0\t0\t0\t0\t-95\t-51\t40\t1", "latitude -95.0 is outside"),
    ("1\t0\t3\t16\t0\t0\t0\t-30\t-51\t40\t1", "11 fields"),
    ("1\t0\t3\t16\t0\t0\t0\t0\tx\t-51\t40\t1", "param1..7 must be numbers"),
])
def test_wpl_bad_rows_name_their_line(tmp_path, row, words):
    p = _write(tmp_path, "m.waypoints", "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30\t-51\t0\t1\n" + row + "\n")
    msg = _refused(p)
    assert msg.startswith(f"{p}:3: ") and words in msg


def test_wpl_other_version_is_refused(tmp_path):
    assert "version 120 is not supported" in _refused(_write(tmp_path, "m.txt", "QGC WPL 120\n"))


def test_wpl_waypoints_as_pois_keep_loiter_holds_and_photos_and_note_the_rest(tmp_path):
    rows = ["0\t1\t0\t16\t0\t0\t0\t0\t-30.0732\t-51.1178\t10\t1",
            "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1",
            "2\t0\t3\t203\t0\t0\t0\t0\t1\t0\t0\t1",  # a photo before any waypoint
            "3\t0\t3\t19\t5\t0\t0\t0\t-30.0724\t-51.1194\t40\t1",  # NAV_LOITER_TIME 5 s
            "4\t0\t3\t203\t0\t0\t0\t0\t1\t0\t0\t1",  # DO_DIGICAM_CONTROL shoot: at the loiter
            "5\t0\t3\t16\t2\t0\t0\t0\t-30.0720\t-51.1190\t40\t1",
            "6\t0\t3\t183\t9\t1500\t0\t0\t0\t0\t0\t1",  # DO_SET_SERVO: not kept
            "7\t0\t3\t16\t0\t0\t0\t0\t-30.0716\t-51.1186\t40\t1",
            "8\t0\t3\t2000\t0\t0\t1\t0\t0\t0\t0\t1",  # IMAGE_START_CAPTURE, one image
            "9\t0\t3\t17\t0\t0\t0\t0\t-30.0712\t-51.1182\t40\t1",  # NAV_LOITER_UNLIM: no time
            "10\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1"]
    doc = read_mission_file(_write(tmp_path, "m.waypoints", "QGC WPL 110\n" + "\n".join(rows) + "\n"))
    assert [(p.hold_s, p.photo) for p in doc.pois] == [(5.0, True), (2.0, None), (None, True), (None, None)]
    notes = " | ".join(doc.poi_notes)
    assert "m.waypoints:4: DO_DIGICAM_CONTROL before the first waypoint" in notes, notes
    assert "m.waypoints:8:" in notes and "SERVO not kept" in notes, notes
    assert "m.waypoints:11:" in notes and "LOITER_UNLIM flown as a PoI with no hold" in notes, notes
    assert ":3:" not in notes and ":12:" not in notes  # take-off and RTL: the executive builds its own


# -- QGroundControl plan ---------------------------------------------------------
def _plan(items, **mission):
    return {"fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
            "geoFence": {"version": 2, "polygons": [], "circles": []}, "rallyPoints": {"version": 2, "points": [
                [-30.07, -51.11, 30]]},
            "mission": dict({"version": 2, "firmwareType": 3, "plannedHomePosition": [-30.0732, -51.1178, 10],
                             "items": items}, **mission)}


def _simple(command, params, frame=3):
    return {"type": "SimpleItem", "command": command, "frame": frame, "autoContinue": True, "doJumpId": 1,
            "params": params}


def test_plan_survey_complex_item_uses_its_generated_items(tmp_path):
    survey = {"type": "ComplexItem", "complexItemType": "survey", "version": 5,
              "polygon": [[-30.07, -51.11], [-30.08, -51.11], [-30.08, -51.12]],
              "TransectStyleComplexItem": {"Items": [_simple(16, [0, 0, 0, None, -30.071, -51.111, 50]),
                                                     _simple(206, [25, 0, 1, 0, 0, 0, 0], frame=2),
                                                     _simple(16, [0, 0, 0, None, -30.079, -51.119, 50])]}}
    p = _write(tmp_path, "s.plan", json.dumps(_plan([_simple(22, [0, 0, 0, None, 0, 0, 50]), survey,
                                                     _simple(20, [0, 0, 0, 0, 0, 0, 0], frame=2)]), indent=4))
    doc = read_mission_file(p)
    assert [it.command for it in doc.items] == [22, 16, 206, 16, 20]
    assert "TransectStyleComplexItem.Items[1]" in doc.items[2].where
    assert len(doc.pois) == 2 and len(doc.rally) == 1 and doc.rally[0].alt == 30


def test_plan_complex_item_without_generated_items_is_refused(tmp_path):
    p = _write(tmp_path, "s.plan", json.dumps(_plan([{"type": "ComplexItem", "complexItemType": "fwLandingPattern"}]),
                                              indent=4))
    msg = _refused(p)
    assert "'fwLandingPattern' holds no generated items" in msg and "mission.items[0]" in msg and f"{p}:" in msg


def test_plan_with_a_comment_is_refused_at_its_line(tmp_path):
    text = json.dumps(_plan([_simple(16, [0, 0, 0, None, -30.07, -51.11, 40])]), indent=4)
    text = text.replace('"fileType"', '// made by hand\n    "fileType"', 1)
    msg = _refused(_write(tmp_path, "c.plan", text))
    assert "c.plan:2:" in msg and "not valid JSON" in msg and "// comment" in msg


def test_plan_item_errors(tmp_path):
    p = _write(tmp_path, "e.plan", json.dumps(_plan([_simple(16, [0, 0, 0]), _simple(16, [0, 0, 0, 0, 95, 0, 1])]),
                                              indent=2))
    msg = _refused(p)
    assert "mission.items[0]: params must be 7 numbers" in msg and "latitude 95.0 is outside" in msg


def test_json_that_is_neither_plan_nor_geojson(tmp_path):
    assert "neither a QGroundControl plan" in _refused(_write(tmp_path, "x.json", '{"a": 1}'))


def test_unknown_text_says_which_formats_it_reads(tmp_path):
    msg = _refused(_write(tmp_path, "x.txt", "hello world\n"))
    assert "text in no format bt-exec reads" in msg and "QGC WPL 110" in msg and "GeoJSON" in msg


# -- writing ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ["out.waypoints", "out.plan"])
def test_written_files_read_back_identically(tmp_path, name):
    items = [SourceItem(22, 6, (0, 0, 0, math.nan, -30.0732, -51.1178, 40)),
             SourceItem(16, 6, (2, 0, 0, math.nan, -30.0724123, -51.1194321, 35.5)),
             SourceItem(203, 2, (0, 0, 0, 0, 1, 0, 0)),
             SourceItem(20, 2, (0,) * 7)]
    home = SourceItem(16, 0, (0, 0, 0, 0, -30.0732, -51.1178, 12.5))
    write_mission_file(tmp_path / name, items, home, "px4")
    doc = read_mission_file(tmp_path / name)

    def same(a, b):
        return (a.command, a.frame, a.autocontinue) == (b.command, b.frame, b.autocontinue) and all(
            (math.isnan(x) and math.isnan(y)) or x == y for x, y in zip(a.params, b.params))
    assert all(same(a, b) for a, b in zip(doc.items, items)) and len(doc.items) == 4
    assert same(doc.home, home)


def test_writing_an_unknown_suffix_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"expected \.waypoints, \.txt, \.plan, \.kml"):
        write_mission_file(tmp_path / "x.gpx", [], None)


def test_a_bad_planned_home_is_reported_at_its_own_line(tmp_path):
    text = json.dumps(_plan([_simple(16, [0, 0, 0, None, -30.07, -51.11, 40])], plannedHomePosition=[-30.07]),
                      indent=4)
    line = next(n for n, row in enumerate(text.splitlines(), start=1) if '"plannedHomePosition"' in row)
    mission_line = next(n for n, row in enumerate(text.splitlines(), start=1) if '"mission"' in row)
    assert line != mission_line
    msg = _refused(_write(tmp_path, "m.plan", text))
    assert f"m.plan:{line}: mission.plannedHomePosition" in msg and "must be [lat, lon, alt]" in msg, msg


@pytest.mark.parametrize("data, encoding, line", [
    ("lat,lon\n-30.07,-51.12\n".encode("utf-16"), "UTF-16", 1),  # a spreadsheet's "Unicode text"
    ("lat,lon\n-30.07,-51.12\n".encode("utf-16-le"), "UTF-16", 1),
    ("name,lat,lon\nS\u00e3o Jo\u00e3o,-30.07,-51.12\n".encode("cp1252"), "Windows-1252 or Latin-1", 2),
])
def test_text_in_another_encoding_says_so_and_to_save_it_as_utf8(tmp_path, data, encoding, line):
    # Once "binary, but not a .poi file", or a raw codec error.
    p = _write(tmp_path, "p.csv", data)
    msg = _refused(p)
    assert msg.startswith(f"{p}:{line}: text in {encoding}, not UTF-8: save it as UTF-8"), msg


# -- KML and KMZ -------------------------------------------------------------------
KML = """<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="http://www.opengis.net/kml/2.2" xmlns:gx="http://www.google.com/kml/ext/2.2">
<Document>
  <Placemark>
    <name>tower</name>
  <ExtendedData><Data name="hold_s"><value>4</value></Data><Data name="photo"><value>true</value></Data></ExtendedData>
    <Point><altitudeMode>relativeToGround</altitudeMode><coordinates>-51.1194,-30.0724,35</coordinates></Point>
  </Placemark>
  <Placemark>
    <name>line</name>
    <LineString>
      <coordinates>
        -51.1185,-30.0724,0
        -51.1176,-30.0724,0 -51.1176,-30.0732,0
      </coordinates>
    </LineString>
  </Placemark>
  <Placemark><name>high</name><Point><altitudeMode>absolute</altitudeMode>
    <coordinates>-51.1170,-30.0740,120</coordinates></Point></Placemark>
  <Placemark><gx:Track><gx:coord>-51.1160 -30.0741 0</gx:coord><gx:coord>-51.1150 -30.0742 0</gx:coord></gx:Track>
  </Placemark>
</Document>
</kml>
"""


def test_kml_placemarks_are_pois_with_their_names_lines_and_data(tmp_path):
    doc = read_mission_file(_write(tmp_path, "p.kml", KML))
    assert doc.format == "kml"
    assert [(p.lat, p.lon) for p in doc.pois] == [(-30.0724, -51.1194), (-30.0724, -51.1185), (-30.0724, -51.1176),
                                                  (-30.0732, -51.1176), (-30.074, -51.117), (-30.0741, -51.116),
                                                  (-30.0742, -51.115)]
    tower, first, _second, third, high = doc.pois[:5]
    assert (tower.name, tower.alt, tower.hold_s, tower.photo) == ("tower", 35.0, 4.0, True)
    assert (first.name, first.alt, third.name) == ("line 1", None, "line 3")  # clampToGround: no altitude kept
    assert [p.where.rsplit(":", 1)[1] for p in doc.pois[:5]] == ["7", "13", "14", "14", "19"]
    assert high.alt is None and any("p.kml:19: altitude 120 m (absolute) is not above home" in n for n in doc.notes)


def test_a_kmz_is_read_as_its_kml(tmp_path):
    import io
    import zipfile
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("doc.kml", KML)
        z.writestr("files/icon.png", b"\x89PNG")
    doc = read_mission_file(_write(tmp_path, "p.kmz", buf.getvalue()))
    assert len(doc.pois) == 7 and doc.pois[0].where.endswith("p.kmz!doc.kml:7")


@pytest.mark.parametrize("change, line, words", [
    (("<Point><altitudeMode>absolute</altitudeMode>", "<Polygon><outerBoundaryIs><LinearRing>"
      "<coordinates>-51.1,-30.0 -51.2,-30.0 -51.2,-30.1 -51.1,-30.0</coordinates></LinearRing></outerBoundaryIs>"
      "</Polygon><Point><altitudeMode>absolute</altitudeMode>"), 18, "Polygon: PoIs are Points or a LineString's"),
    (("-51.1176,-30.0732,0", "-51.1176;-30.0732"), 14, "coordinates '-51.1176;-30.0732': expected lon,lat"),
    (("-51.1185,-30.0724,0", "-51.1185,-95.0724,0"), 13, "latitude -95.0724 is outside"),
    (("<name>line</name>", "<name>line</nam>"), 10, "not valid KML (XML): mismatched tag"),
    (("<value>4</value>", "<value>soon</value>"), 6, "ExtendedData hold_s 'soon': expected a number"),
])
def test_bad_kml_is_refused_at_its_line(tmp_path, change, line, words):
    p = _write(tmp_path, "p.kml", KML.replace(*change))
    msg = _refused(p)
    assert f"{p}:{line}" in msg and words in msg, msg


def test_the_deferred_built_in_formats_say_what_their_formats_say():
    from executive.mission.files.registry import BUILTIN

    for entry in BUILTIN:
        fmt = entry.load()
        said = (entry.name, entry.label, entry.suffixes, entry.writes)
        assert said == (fmt.name, fmt.label, fmt.suffixes, fmt.writes), entry.module


def test_a_mission_reading_a_binary_poi_file_loads_no_other_format(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[4]
    probe = ("import sys; from executive.cli.main import main; code = main(['check', 'missions/survey.yaml']); "
             "print(sorted(m for m in sys.modules if m.startswith('executive.mission.files.')))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, cwd=root)
    assert out.returncode == 0, out.stderr
    loaded = out.stdout.strip().splitlines()[-1]
    assert loaded == str([f"executive.mission.files.{m}" for m in ("binary_poi", "checks", "document", "format",
                                                                   "registry")]), loaded
