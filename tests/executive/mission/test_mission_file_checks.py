"""A mission's PoI file is read and held to its altitude and geofence by `check`, before any connection."""

import textwrap

from executive.cli.main import main
from tests.conftest import ROOT, SHARED

REAL = SHARED / "fixtures" / "real-world"
SURVEY_TREE = ROOT / "trees" / "survey.yaml"


def _mission(tmp_path, pois, **params):
    lines = "".join(f"  {k}: {v}\n" for k, v in dict({"altitude_m": 40}, **params).items())
    p = tmp_path / "m.yaml"
    p.write_text(f"name: t\ntree: {SURVEY_TREE}\npois:\n{textwrap.indent(pois, '  ')}\nparameters:\n{lines}")
    return p


def _check(path, capsys):
    code = main(["check", str(path)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_altitude_above_the_geofence_ceiling_is_refused_at_check(tmp_path, capsys):
    p = _mission(tmp_path, "- [-30.07, -51.11]", altitude_m=40, max_altitude_m=10)
    code, _, err = _check(p, capsys)
    assert code == 2 and "m.yaml:4:5: PoI 1: altitude 40 m is above the geofence ceiling max_altitude_m 10 m" in err


def test_an_rtl_altitude_above_the_geofence_ceiling_is_refused_at_its_line(tmp_path, capsys):
    p = _mission(tmp_path, "- [-30.07, -51.11]", return_altitude_m=130, max_altitude_m=120)
    code, _, err = _check(p, capsys)
    assert code == 2 and "m.yaml:7:3: the RTL altitude 130 m is above the geofence ceiling max_altitude_m 120 m" \
        in err, err
    code, _, err = _check(_mission(tmp_path, "- [-30.07, -51.11]", return_altitude_m=120, max_altitude_m=120),
                          capsys)
    assert code == 0, err


def test_a_csv_poi_above_the_ceiling_names_its_line(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("lat,lon,alt\n-30.07,-51.11,30\n-30.08,-51.12,150\n")
    code, _, err = _check(_mission(tmp_path, "file: p.csv", max_altitude_m=120), capsys)
    assert code == 2 and "p.csv:3: PoI 2: altitude 150 m is above" in err


def test_pois_no_home_can_hold_are_refused_at_check(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("lat,lon\n-30.07,-51.11\n-30.07,-51.00\n")  # about 10.6 km apart
    code, _, err = _check(_mission(tmp_path, "file: p.csv", max_distance_m=800), capsys)
    assert code == 2 and "no home keeps both within max_distance_m 800 m" in err and "p.csv:3" in err


def test_empty_and_unreadable_poi_files(tmp_path, capsys):
    (tmp_path / "empty.poi").write_bytes(b"")
    code, _, err = _check(_mission(tmp_path, "file: empty.poi"), capsys)
    assert code == 2 and "empty file" in err


def test_use_mission_with_a_poi_format_is_refused(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("lat,lon\n-30.07,-51.11\n")
    code, _, err = _check(_mission(tmp_path, "file: p.csv\nuse: mission"), capsys)
    assert code == 2 and "use: mission needs a mission file" in err


def test_unknown_format_and_use_values(tmp_path, capsys):
    (tmp_path / "p.csv").write_text("lat,lon\n-30.07,-51.11\n")
    code, _, err = _check(_mission(tmp_path, "file: p.csv\nformat: shapefile\nuse: fly"), capsys)
    assert code == 2 and "format" in err and "shapefile" in err and "'geojson', 'kml'" in err


def test_a_waypoints_file_as_pois_and_as_mission(tmp_path, capsys):
    wpl = REAL / "qgc_wpl" / "uas_lol__mission.waypoints"
    if not wpl.exists():
        import pytest
        pytest.skip(f"{wpl} is absent")
    code, _out, err = _check(_mission(tmp_path, f"file: {wpl}\nuse: mission", max_altitude_m=120,
                                     max_distance_m=800), capsys)
    assert code == 0, err
    code, _, err = _check(_mission(tmp_path, f"file: {wpl}\nuse: pois", max_altitude_m=50), capsys)
    assert code == 2 and "uas_lol__mission.waypoints:3: PoI 1: altitude 100 m is above" in err


def test_a_plans_fence_becomes_the_missions_fence(tmp_path, capsys):
    plan = REAL / "px4_plan" / "PX4-Autopilot__multicopter_mission_geofence_avoid.plan"
    if not plan.exists():
        import pytest
        pytest.skip(f"{plan} is absent")
    code, out, err = _check(_mission(tmp_path, f"file: {plan}\nuse: mission", max_altitude_m=120), capsys)
    assert code == 0, err
    assert ("fence: exclusion polygon of 4 vertices, inclusion polygon of 4 vertices, exclusion circle of "
            "111.054 m, ceiling 120 m; 0 rally points; action rtl; autopilot_fence enable") in out, out


WINCH = '''
from behaviours.base import Leaf, Status
from executive.schema.ports import Port


class Winch(Leaf):
    """Lowers a sensor on a cable; its ports share the fence's names but are no fence."""

    ports = (Port("max_altitude_m", float, 5.0, "the cable's length", minimum=0.0),
             Port("max_distance_m", float, 1.0, "how far the sensor may swing", minimum=0.0))

    def update(self) -> Status:
        return Status.SUCCESS
'''


def _tree_with_a_winch(tmp_path, ceiling):
    (tmp_path / "winch.py").write_text(WINCH)
    tree = tmp_path / "t.yaml"
    tree.write_text(textwrap.dedent(f"""\
        leaves: [winch.py]
        root:
          sequence:
            memory: true
            children:
              - Winch: {{max_altitude_m: 5, max_distance_m: 1}}
              - GeofenceBreach: {{max_altitude_m: {ceiling}, max_distance_m: 500}}
              - ReadPOIs
              - PlanRoute: {{altitude_m: 40}}
              - BuildMission: {{altitude_m: 40}}
        """))
    mission = tmp_path / "m.yaml"
    mission.write_text(f"name: t\ntree: {tree}\npois:\n  - [-30.07, -51.11]\n  - [-30.0701, -51.1101]\n")
    return mission


def test_the_limits_come_from_the_leaves_with_the_fence_and_builder_roles_not_from_a_port_name(tmp_path, capsys):
    code, _, err = _check(_tree_with_a_winch(tmp_path, ceiling=120), capsys)
    assert code == 0, err  # the winch's cable (5 m) and swing (1 m) are not the fence
    code, _, err = _check(_tree_with_a_winch(tmp_path, ceiling=30), capsys)
    assert code == 2 and "PoI 1: altitude 40 m is above the geofence ceiling max_altitude_m 30 m" in err
