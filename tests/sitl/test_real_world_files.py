"""Every real-world file meant for ArduCopter, uploaded as it is (use: mission) to ArduCopter SITL, with its
fence and rally points where it has them; and the QGroundControl plans to PX4 SITL.

Each is either read back equal under the autopilot-aware comparison, refused by
ArduCopter with its MAV_MISSION_RESULT named, or refused by bt-exec before
anything is sent (a file that is no mission); the table says which, and a file
that changes column fails.
"""

import pytest

from tests.conftest import SHARED
from tests.sitl.conftest import bt_exec

REAL = SHARED / "fixtures" / "real-world"

VERIFIED = "verified"
FENCE_VERIFIED = "fence verified"  # a file of a fence (and rally points) only: those uploaded and read back
# file -> VERIFIED, FENCE_VERIFIED, ("refused", MAV_MISSION_RESULT name) by ArduCopter, ("fence refused", its
# MAV_MISSION_RESULT name), or ("not a mission", words) by bt-exec
EXPECTED = {
    "ardupilot_autotest/ardupilot__FarOrigin__copter_mission.txt": VERIFIED,
    "ardupilot_autotest/ardupilot__copter_terrain_mission.txt": VERIFIED,
    "ardupilot_autotest/ardupilot__AuxFunctionsInMission__aux_functions.txt": ("refused", "unsupported"),
    "ardupilot_autotest/ardupilot__TestGripperMission__copter-gripper-mission.txt": VERIFIED,
    "ardupilot_autotest/ardupilot__CopterMission__copter_mission_CHIAI.txt": VERIFIED,
    "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__text.txt": VERIFIED,
    "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__justhome.txt": ("not a mission", "no mission items"),
    "ardupilot_autotest/ardupilot__MISSION_CHECKSUM__empty.txt": ("not a mission", "no mission items"),
    # MAV_CMD_NAV_FENCE_HOME_CIRCLE_INCLUSION (5005, MAVLink's development set): ArduCopter 4.1 refuses it.
    "ardupilot_autotest/ardupilot__HomeCircleInclusionFence__single_home_circle.txt": ("fence refused",
                                                                                       "unsupported"),
    "ardupilot_autotest/ardupilot__AC_Avoidance_Proximity__copter-avoidance-fence.txt": ("not a mission",
                                                                                       "MAVProxy fence"),
    "ardupilot_autotest/ardupilot__Mission__Dalby-OBC2016-fence.txt": ("not a mission", "MAVProxy fence"),
    "qgc_wpl/uas_lol__mission.waypoints": VERIFIED,
    # Its polygon declares 5 vertices and has 4: bt-exec sends the 4 it has, each saying 4 (a note says so).
    "qgc_wpl/fence_test__mission.waypoints": FENCE_VERIFIED,
    "qgc_wpl/qgroundcontrol__MissionPlanner.waypoints": VERIFIED,
    "qgc_wpl/aircart_movement__mission.waypoints": VERIFIED,
    "qgc_wpl/station-vehicle-connector__mission.waypoints": VERIFIED,
    "qgc_wpl_malformed/backend__mission.waypoints": ("not a mission", "header"),
}


@pytest.mark.skipif(not REAL.is_dir(), reason=f"{REAL} is absent")
def test_every_ardupilot_file_uploads_and_reads_back_or_is_refused_with_its_result(arducopter):
    assert _outcomes(arducopter.url, EXPECTED) == {}


# The QGroundControl plans, as PX4 takes them (QGC's own files are for either autopilot).
PX4_EXPECTED = {
    "px4_plan/PX4-Autopilot__multicopter_mission_geofence_avoid.plan": VERIFIED,
    "px4_plan/PX4-Autopilot__triangle_gripper_package_delivery.plan": VERIFIED,
    "px4_plan/PX4-Autopilot__MC_mission_box.plan": VERIFIED,
    "qgc_plan/qgroundcontrol__SectionTest.plan": VERIFIED,
    "qgc_plan/qgroundcontrol__simple_square.plan": VERIFIED,
    "qgc_plan/idt-assignments__mission.plan": VERIFIED,
    "qgc_plan/qgroundcontrol__ce_geofence_rd_2.plan": FENCE_VERIFIED,
    # Made for ArduPilot (firmwareType 3): PX4 1.17 refuses its NAV_TAKEOFF in frame 2 and NAV_LOITER_TURNS.
    "qgc_plan_legacy/qgroundcontrol__OldFileFormat.mission": ("refused", "unsupported"),
}


def _outcomes(url, expected, fences=None):
    """Each file's outcome against ``expected``; ``fences`` collects the fence items each verified file sent."""
    fences = {} if fences is None else fences
    got, wrong = {}, {}
    for name in expected:
        code, out, err = bt_exec("upload", str(REAL / name), "--connect", url, "--json", timeout=120)
        if code == 2:
            got[name] = ("not a mission", err.strip())
        elif code == 0 and out is not None and out["result"] == "not_sent" and out.get("fence", {}).get("verified"):
            got[name] = FENCE_VERIFIED
        elif out is not None and out["result"] == "not_sent" and "fence" in out:
            got[name] = ("fence refused", out["fence"]["result"], out["fence"].get("detail"))
        elif out is not None and out["result"] == "accepted" and out["verified"] and all(
                out[k]["result"] == "not_sent" or (out[k]["result"] == "accepted" and out[k]["verified"])
                for k in ("fence", "rally") if k in out):
            got[name] = VERIFIED  # with the file's fence and rally points, where it has them
            if "fence" in out:
                fences[name] = out["fence"]["items"]
        elif out is not None:
            got[name] = ("refused", out["result"], out.get("verify_error"))
        else:
            got[name] = ("no answer", code, err[-300:])
    for name, want in expected.items():
        result = got[name]
        if want in (VERIFIED, FENCE_VERIFIED):
            ok = result == want
        else:
            ok = result[0] == want[0] and want[1] in str(result[1])
        if not ok:
            wrong[name] = (want, result)
    return wrong


@pytest.mark.skipif(not REAL.is_dir(), reason=f"{REAL} is absent")
def test_every_plan_uploads_to_px4_and_reads_back_or_is_refused_with_its_result(px4):
    fences: dict = {}
    assert _outcomes(px4.url, PX4_EXPECTED, fences) == {}
    # PX4's geofence-avoid plan: its two polygons and its circle went up with its mission, and read back equal.
    assert fences["px4_plan/PX4-Autopilot__multicopter_mission_geofence_avoid.plan"] == 9, fences
