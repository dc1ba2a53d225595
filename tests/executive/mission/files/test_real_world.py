"""Every file under ../shared/fixtures/real-world/ loads with the right items or is refused with file:line."""

import math

import pytest

from executive.mission.files import read_mission_file
from executive.mission.files.checks import Limits, check_document
from executive.schema.yaml_source import Problems
from tests.conftest import SHARED

REAL = SHARED / "fixtures" / "real-world"
pytestmark = pytest.mark.skipif(not REAL.is_dir(), reason=f"{REAL} is absent")

# file -> (format, mission items (home apart), home?, PoIs, fence shapes, rally points)
LOADS = {
    "qgc_wpl/uas_lol__mission.waypoints": ("wpl", 5, True, 5, 0, 0),
    "qgc_wpl/fence_test__mission.waypoints": ("wpl", 0, True, 0, 1, 0),
    "qgc_wpl/qgroundcontrol__MissionPlanner.waypoints": ("wpl", 5, True, 5, 0, 0),
    "qgc_wpl/aircart_movement__mission.waypoints": ("wpl", 7, False, 5, 0, 0),
    "qgc_wpl/station-vehicle-connector__mission.waypoints": ("wpl", 3, True, 1, 0, 0),
    "ardupilot_autotest/ardupilot__FarOrigin__copter_mission.txt": ("wpl", 12, True, 6, 0, 0),
    "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__text.txt": ("wpl", 372, True, 370, 0, 0),
    "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__justhome.txt": ("wpl", 0, True, 0, 0, 0),
    "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__empty.txt": ("wpl", 0, False, 0, 0, 0),
    "ardupilot_autotest/ardupilot__copter_terrain_mission.txt": ("wpl", 4, True, 2, 0, 0),
    "ardupilot_autotest/ardupilot__AuxFunctionsInMission__aux_functions.txt": ("wpl", 4, True, 0, 0, 0),
    "ardupilot_autotest/ardupilot__TestGripperMission__copter-gripper-mission.txt": ("wpl", 4, True, 0, 0, 0),
    "ardupilot_autotest/ardupilot__CopterMission__copter_mission_CHIAI.txt": ("wpl", 4, True, 1, 0, 0),
    "ardupilot_autotest/ardupilot__HomeCircleInclusionFence__single_home_circle.txt": ("wpl", 0, False, 0, 1, 0),
    "px4_plan/PX4-Autopilot__multicopter_mission_geofence_avoid.plan": ("plan", 5, True, 3, 3, 0),
    "px4_plan/PX4-Autopilot__triangle_gripper_package_delivery.plan": ("plan", 4, True, 2, 0, 0),
    "px4_plan/PX4-Autopilot__MC_mission_box.plan": ("plan", 6, True, 4, 0, 0),
    "qgc_plan/qgroundcontrol__SectionTest.plan": ("plan", 5, True, 3, 0, 0),
    "qgc_plan/qgroundcontrol__ce_geofence_rd_2.plan": ("plan", 0, True, 0, 2, 0),
    "qgc_plan/qgroundcontrol__simple_square.plan": ("plan", 5, True, 4, 0, 0),
    "qgc_plan/idt-assignments__mission.plan": ("plan", 40, True, 40, 0, 0),
    "qgc_plan_legacy/qgroundcontrol__OldFileFormat.mission": ("plan", 6, True, 4, 0, 0),
}
# file -> (line, words of the message)
REFUSED = {
    "qgc_wpl_malformed/backend__mission.waypoints": (1, "no 'QGC WPL 110' header"),
    "ardupilot_autotest/ardupilot__AC_Avoidance_Proximity__copter-avoidance-fence.txt": (1, "MAVProxy fence"),
    "ardupilot_autotest/ardupilot__Mission__Dalby-OBC2016-fence.txt": (1, "MAVProxy fence"),
}


def test_every_shared_file_is_listed_here():
    files = {str(p.relative_to(REAL)) for p in REAL.rglob("*") if p.is_file() and p.name != "PROVENANCE.md"}
    assert files == set(LOADS) | set(REFUSED)


@pytest.mark.parametrize("name", sorted(LOADS))
def test_loads_with_the_right_items(name):
    fmt, n_items, has_home, n_pois, n_fence, n_rally = LOADS[name]
    doc = read_mission_file(REAL / name)
    assert (doc.format, len(doc.items or ()), doc.home is not None, len(doc.pois), len(doc.fence),
            len(doc.rally)) == (fmt, n_items, has_home, n_pois, n_fence, n_rally)
    for item in doc.items or ():
        assert str(REAL / name) in item.where  # every item says where it came from


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_is_refused_with_file_and_line(name):
    line, words = REFUSED[name]
    with pytest.raises(Problems) as exc:
        read_mission_file(REAL / name)
    assert str(exc.value).startswith(f"{REAL / name}:{line}: ") and words in str(exc.value)


def test_far_origin_keeps_do_jump_condition_yaw_and_here():
    doc = read_mission_file(REAL / "ardupilot_autotest/ardupilot__FarOrigin__copter_mission.txt")
    assert doc.home.alt == pytest.approx(1015.559998) and doc.home.frame == 0
    names = [it.name for it in doc.items]
    assert names[2] == "CONDITION_YAW" and doc.items[2].params[:4] == (640, 20, 1, 1)
    jump = doc.items[9]
    assert jump.name == "DO_JUMP" and jump.params[:2] == (8, 1) and jump.frame == 0
    assert doc.items[3].name == "NAV_LOITER_TIME" and doc.items[3].here
    assert doc.items[10].here and doc.items[10].alt == 0
    assert names[-1] == "NAV_RETURN_TO_LAUNCH"
    assert any("0/0" in n for n in doc.poi_notes)  # the "here" items are not PoIs, and it says so


def test_row_zero_that_is_a_take_off_is_not_taken_for_home():
    doc = read_mission_file(REAL / "qgc_wpl/aircart_movement__mission.waypoints")
    assert doc.home is None and doc.items[0].name == "NAV_TAKEOFF" and doc.items[0].alt == 10
    assert doc.items[-1].name == "NAV_LAND"


def test_crlf_files_read_like_lf_ones():
    doc = read_mission_file(REAL / "qgc_wpl/qgroundcontrol__MissionPlanner.waypoints")
    assert doc.home.lat == 47.660459 and doc.home.alt == 5.21
    assert [round(p.lat, 6) for p in doc.pois][:2] == [47.661298, 47.661030]
    assert all(p.alt == 100 for p in doc.pois)


def test_fence_rows_are_a_fence_not_a_mission():
    doc = read_mission_file(REAL / "qgc_wpl/fence_test__mission.waypoints")
    assert doc.items == () and len(doc.fence[0].vertices) == 4 and doc.fence[0].inclusion
    assert any("declares 5 vertices" in n for n in doc.notes)  # param1 says 5, four rows follow
    errors, _ = check_document(doc, "mission", Limits())
    assert "only a fence" in errors[0].message
    errors, _ = check_document(doc, "pois", Limits())
    assert "only a fence" in errors[0].message


def test_home_circle_fence():
    doc = read_mission_file(REAL / "ardupilot_autotest/ardupilot__HomeCircleInclusionFence__single_home_circle.txt")
    assert doc.fence[0].around_home and doc.fence[0].radius_m == 50


def test_terrain_mission_7000_km_from_its_home_is_refused_by_the_geofence():
    doc = read_mission_file(REAL / "ardupilot_autotest/ardupilot__copter_terrain_mission.txt")
    assert doc.items[1].frame == 10
    errors, _ = check_document(doc, "mission", Limits(max_distance_m=800))
    assert errors and "beyond max_distance_m 800 m" in errors[0].message and ":4" in str(errors[0].loc)
    assert check_document(doc, "mission", Limits())[0] == []


def test_plan_nulls_are_nan_and_the_fence_is_kept():
    doc = read_mission_file(REAL / "px4_plan/PX4-Autopilot__multicopter_mission_geofence_avoid.plan")
    assert math.isnan(doc.items[0].params[3])
    assert doc.items[-1].name == "NAV_RETURN_TO_LAUNCH" and doc.items[-1].frame == 2
    kinds = sorted((s.kind, s.inclusion) for s in doc.fence)
    assert kinds == [("circle", False), ("polygon", False), ("polygon", True)]
    circle = next(s for s in doc.fence if s.kind == "circle")
    assert circle.radius_m == pytest.approx(111.0536, abs=1e-3)
    items = circle.mission_items()
    assert items[0].mission_type == 1 and items[0].command == 5004  # MAV_MISSION_TYPE_FENCE, CIRCLE_EXCLUSION


def test_older_plan_layouts():
    section = read_mission_file(REAL / "qgc_plan/qgroundcontrol__SectionTest.plan")
    mount = section.items[3]
    assert mount.name == "DO_MOUNT_CONTROL" and mount.frame == 2 and mount.alt == 2
    old = read_mission_file(REAL / "qgc_plan_legacy/qgroundcontrol__OldFileFormat.mission")
    assert old.items[0].name == "NAV_TAKEOFF" and old.items[0].frame == 2
    assert old.items[1].name == "NAV_LOITER_TURNS" and old.items[1].lat == pytest.approx(47.66031661)
    assert ":" in old.items[0].where and "items[0]" in old.items[0].where


def test_duplicate_jump_ids_and_no_trailing_newline():
    doc = read_mission_file(REAL / "qgc_plan/idt-assignments__mission.plan")
    assert len(doc.items) == 40 and all(it.name == "NAV_WAYPOINT" for it in doc.items)


def test_consecutive_duplicate_points_are_merged_with_a_note():
    doc = read_mission_file(REAL / "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__text.txt")
    assert len(doc.items) == 372  # flown as it is, nothing merged
    merged = [n for n in doc.poi_notes if "merged" in n]
    assert len(doc.pois) + len(merged) == 372 and merged
