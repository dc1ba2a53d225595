"""The mission's one fence: its shapes, the loader's fence:/rally:/autopilot_fence:, the checks that refuse a PoI
in a zone, and the parameters each autopilot is given."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.identity import Autopilot
from executive.mission.fence import FenceAction, FenceShape, Geofence, RallyPoint
from executive.vehicle.fence import fence_parameters, fence_switch
from tests.conftest import ROOT

SQUARE = ((-30.0700, -51.1220), (-30.0750, -51.1220), (-30.0750, -51.1150), (-30.0700, -51.1150))


def test_a_polygon_holds_what_is_inside_it_and_not_what_is_outside():
    square = FenceShape(True, SQUARE)
    assert square.contains(-30.0725, -51.1185)
    assert not square.contains(-30.0760, -51.1185)  # 110 m south of its south edge
    assert not square.contains(-30.0725, -51.1100)


def test_a_circle_holds_by_its_radius_and_one_around_home_needs_home():
    circle = FenceShape(False, center=(-30.0724, -51.1176), radius_m=20)
    assert circle.contains(-30.0724, -51.1175)  # ~10 m east
    assert not circle.contains(-30.0724, -51.1170)  # ~58 m east
    around_home = FenceShape(True, radius_m=100, around_home=True)
    assert around_home.contains(-30.0724, -51.1176) is None
    assert around_home.contains(-30.0724, -51.1176, home=(-30.0724, -51.1180))


def test_outside_names_the_zone_broken():
    fence = Geofence((FenceShape(True, SQUARE, where="m.yaml:7:18"),
                      FenceShape(False, center=(-30.0724, -51.1176), radius_m=20, where="m.yaml:8:18")),
                     max_distance_m=500)
    home = (-30.0725, -51.1185)
    assert fence.outside(-30.0725, -51.1190, home) is None
    assert fence.outside(-30.0724, -51.1176, home) == "inside the exclusion circle of 20 m (m.yaml:8:18)"
    assert fence.outside(-30.0760, -51.1185, home) == "outside the inclusion polygon of 4 vertices (m.yaml:7:18)"
    assert fence.outside(-30.0725, -51.1000, home).startswith("1780 m from home > 500 m")


def test_fence_items_carry_the_vertex_count_and_the_radius():
    fence = Geofence((FenceShape(True, SQUARE), FenceShape(False, center=(-30.0724, -51.1176), radius_m=20.5)),
                     rally=(RallyPoint(-30.0729, -51.1190, 30),))
    items = fence.fence_items()
    assert [i.command for i in items] == [mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION] * 4 + \
        [mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION]
    assert [i.param1 for i in items] == [4, 4, 4, 4, 20.5]
    assert {i.mission_type for i in items} == {mavlink.MAV_MISSION_TYPE_FENCE}
    (rally,) = fence.rally_items()
    assert (rally.command, rally.mission_type, rally.x, rally.y, rally.z) == \
        (mavlink.MAV_CMD_NAV_RALLY_POINT, mavlink.MAV_MISSION_TYPE_RALLY, -300729000, -511190000, 30.0)


def test_each_autopilot_gets_its_own_parameters_enable_last():
    fence = Geofence((FenceShape(True, SQUARE),), max_distance_m=800, max_altitude_m=120, action=FenceAction.LAND)
    assert fence_parameters(Autopilot.ARDUPILOT, fence) == [
        ("FENCE_TYPE", 7.0), ("FENCE_ACTION", 2.0), ("FENCE_ALT_MAX", 120), ("FENCE_RADIUS", 800),
        ("FENCE_ENABLE", 1.0)]
    assert fence_parameters(Autopilot.PX4, fence) == [("GF_MAX_HOR_DIST", 800), ("GF_MAX_VER_DIST", 120),
                                                      ("GF_ACTION", 5.0)]
    only_ceiling = Geofence(max_altitude_m=60)
    assert fence_parameters(Autopilot.ARDUPILOT, only_ceiling)[0] == ("FENCE_TYPE", 1.0)
    assert fence_parameters(Autopilot.OTHER, fence) == [] and fence_switch(Autopilot.OTHER) is None


def _mission(tmp_path, body: str) -> str:
    (tmp_path / "path.poi").write_bytes((ROOT / "missions" / "path.poi").read_bytes())
    path = tmp_path / "m.yaml"
    path.write_text(f"name: fenced\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: {{file: path.poi}}\n{body}"
                    "parameters: {altitude_m: 40, end: rtl, max_distance_m: 800, max_altitude_m: 120}\n")
    return str(path)


def _check(path, capsys) -> tuple[int, str, str]:
    from executive.cli.main import main
    code = main(["check", path])
    out, err = capsys.readouterr()
    return code, out, err


def test_a_mission_fence_is_checked_with_file_and_line(tmp_path, capsys):
    path = _mission(tmp_path, """fence:
  action: sometimes
  zones:
    - exclusion: [[1, 2]]
    - inclusion: {center: [-30.07, -51.11]}
    - [[-30.07, -51.12], [-30.08, -51.12], [-30.08, -51.11]]
rally:
  - [1, 2]
autopilot_fence: maybe
""")
    code, _, err = _check(path, capsys)
    assert code == 2
    assert "m.yaml:12:18: autopilot_fence must be one of 'enable', 'upload', 'off', not 'maybe'" in err
    assert "m.yaml:5:11: fence action must be one of" in err
    assert "m.yaml:7:18: fence zone 1: a polygon needs at least 3 vertices, not 1" in err
    assert "m.yaml:8:18: fence zone 2: expected {inclusion: ZONE} or {exclusion: ZONE}" in err
    assert "m.yaml:9:7: fence zone 3: expected" in err
    assert "m.yaml:11:5: rally point 1: expected [lat, lon, alt_m] or {lat, lon, alt_m}" in err


@pytest.mark.parametrize(("radius", "said"), [
    ("1.0e+12", "not 1e+12"), ("0", "not 0"), ("-5", "not -5"), ("wide", "not 'wide'")])
def test_a_circles_radius_out_of_range_says_the_range_and_echoes_the_value(tmp_path, capsys, radius, said):
    path = _mission(tmp_path, f"fence:\n  zones:\n    - exclusion: {{center: [-30.07, -51.11], radius_m: {radius}}}\n")
    code, _, err = _check(path, capsys)
    assert code == 2
    assert f"m.yaml:6:55: fence zone 1: radius_m must be metres above 0 and below 1000000 (1000 km), {said}" in err, err


def test_a_poi_in_an_exclusion_zone_and_a_rally_point_outside_the_fence_are_refused(tmp_path, capsys):
    path = _mission(tmp_path, """fence:
  zones:
    - inclusion: [[-30.0700, -51.1220], [-30.0750, -51.1220], [-30.0750, -51.1150], [-30.0700, -51.1150]]
    - exclusion: {center: [-30.0724, -51.1176], radius_m: 20}
rally:
  - [-30.0729, -51.1190, 30]
  - {lat: -30.0800, lon: -51.1190, alt_m: 30}
""")
    code, _, err = _check(path, capsys)
    assert code == 2
    assert "path.poi: byte 32: PoI 3 at -30.0724000, -51.1176000 is inside the exclusion circle of 20 m at " \
           f"{tmp_path}/m.yaml:7:18" in err
    assert f"{tmp_path}/m.yaml:10:5: rally point 2 at -30.0800000, -51.1190000 is outside the inclusion polygon " \
           f"of 4 vertices at {tmp_path}/m.yaml:6:18" in err


def test_check_prints_the_fence_as_it_will_go_up(tmp_path, capsys):
    path = _mission(tmp_path, """fence:
  action: land
  zones:
    - inclusion: [[-30.0700, -51.1220], [-30.0750, -51.1220], [-30.0750, -51.1150], [-30.0700, -51.1150]]
rally:
  - [-30.0729, -51.1190, 30]
autopilot_fence: upload
""")
    code, out, err = _check(path, capsys)
    assert code == 0, err
    assert "fence: inclusion polygon of 4 vertices, 800 m around home, ceiling 120 m; 1 rally points; action land; " \
           "autopilot_fence upload" in out


@pytest.mark.parametrize("name", ["survey.yaml", "inspect.yaml", "grid.yaml"])
def test_the_shipped_missions_have_their_guard_limits_as_the_fence(name):
    from behaviours import leaf_registry
    from executive.flight.mission_file import load_mission
    mission = load_mission(ROOT / "missions" / name, leaf_registry())
    assert mission.geofence.defined and mission.autopilot_fence == "enable"


def test_a_bare_off_is_off_though_yaml_reads_it_as_false(tmp_path):
    from behaviours import leaf_registry
    from executive.flight.mission_file import load_mission
    mission = load_mission(_mission(tmp_path, "autopilot_fence: off\n"), leaf_registry())
    assert mission.autopilot_fence == "off"
