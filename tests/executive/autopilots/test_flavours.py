"""A new autopilot flavour is one module and one registration: this module is that module.

The test-only flavour below (``testpilot``, HEARTBEAT.autopilot AUTOQUAD) is registered in one place, the fixture,
and every part of the executive that differs by autopilot uses it: the name a mission and the CLI take, the
vehicle's modes and their numbers, the mission capacity, what it keeps of an item, the photo item, the waypoint
yaw, the fence parameters, the parameter encoding, the readiness rule and the link's stream requests. A second
flavour for ArduPilot fixed-wings shows a flavour keyed on the vehicle class (HEARTBEAT.type) as well.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import pytest

from executive.autopilots.ardupilot import ARDUCOPTER
from executive.autopilots.capacity import capacity_note
from executive.autopilots.flavour import FenceSwitch, Flavour, VehicleClass
from executive.autopilots.identity import Autopilot
from executive.autopilots.modes import ModeRole, ModeRoles
from executive.autopilots.registry import autopilot_names, flavour_for, flavour_of, register, unregister
from executive.autopilots.storage import STRICT
from executive.cli.main import main
from executive.mavlink.mavutil_v2 import mavutil
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.quirks import link_quirks
from executive.mavlink.streams import StreamRequests
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.fence import FenceAction, Geofence
from executive.mission.types import Poi
from executive.tree.testing import FakeVehicle, snapshot
from executive.vehicle.fence import fence_parameters, fence_switch
from executive.vehicle.mavlink_vehicle import Vehicle
from executive.vehicle.readiness import not_ready_reason
from tests.conftest import ROOT
from tests.executive.vehicle.test_vehicle import RecordingLink

M = mavutil.mavlink
TESTPILOT_ID = M.MAV_AUTOPILOT_AUTOQUAD


@dataclass(frozen=True)
class PilotFlavour(Flavour):
    """Its fence is one parameter: the radius (TP_FENCE_M)."""

    def fence_parameters(self, max_altitude_m: float, max_distance_m: float, shapes: bool,
                         action: str) -> list[tuple[str, float]]:
        return [("TP_FENCE_M", max_distance_m)]


TESTPILOT = PilotFlavour(
    name="testpilot", mav_autopilot=TESTPILOT_ID, label="Testpilot",
    roles=ModeRoles(arm="HOLD", mission="MISSION", rtl="HOME", land="DOWN", pause="HOLD"),
    modes={"HOLD": (1.0, 1.0), "MISSION": (1.0, 2.0), "HOME": (1.0, 3.0), "DOWN": (1.0, 4.0)},
    mission_capacity=20, measured_on="the Testpilot bench",
    storage=STRICT,
    fence_switch=FenceSwitch("TP_FENCE_M", (0.0,)),
    photo=MissionItem(M.MAV_CMD_DO_DIGICAM_CONTROL, frame=M.MAV_FRAME_MISSION, x=7),
    waypoint_yaw=90.0,
    params_bytewise=True,
    ekf_status_always=True,
)

# An ArduPilot flavour for fixed-wings only (test-only: not ArduPlane's real roles).
WINGS = Flavour(name="ardupilot", mav_autopilot=M.MAV_AUTOPILOT_ARDUPILOTMEGA, label="test wings",
                vehicle_classes=frozenset({VehicleClass.FIXED_WING}),
                roles=ModeRoles(arm="FBWA", mission="AUTO", rtl="RTL", land="RTL", pause="LOITER"),
                modes={"LOITER": (1.0, 12.0)}, link=ARDUCOPTER.link)


@pytest.fixture
def testpilot():
    register(TESTPILOT)
    yield Autopilot("testpilot")
    unregister(TESTPILOT)


@pytest.fixture
def wings():
    register(WINGS)
    yield WINGS
    unregister(WINGS)


class PilotLink(RecordingLink):
    def __init__(self, vehicle_type=M.MAV_TYPE_QUADROTOR):
        super().__init__(Autopilot.ARDUPILOT)
        self.mav_autopilot = TESTPILOT_ID
        self.vehicle_type = vehicle_type


def test_its_name_is_an_autopilot_heard_by_its_heartbeat(testpilot):
    assert testpilot is Autopilot.of(TESTPILOT_ID) and testpilot.mav_autopilot == TESTPILOT_ID
    assert autopilot_names() == ("ardupilot", "px4", "testpilot")
    assert flavour_of(TESTPILOT_ID, M.MAV_TYPE_HEXAROTOR) is TESTPILOT
    assert testpilot.accepts(Autopilot.of(TESTPILOT_ID)) and testpilot.to_build_for() is testpilot


def test_unregistered_it_is_gone():
    assert "testpilot" not in autopilot_names() and Autopilot.of(TESTPILOT_ID) is Autopilot.OTHER
    with pytest.raises(ValueError, match="not a known autopilot"):
        Autopilot("testpilot")
    assert flavour_of(TESTPILOT_ID).storage is STRICT and link_quirks(TESTPILOT_ID).data_stream_groups is False


def test_the_vehicle_uses_its_modes_and_their_numbers(testpilot):
    link = PilotLink()
    vehicle = Vehicle(link)
    assert vehicle.flavour is TESTPILOT and vehicle.modes[ModeRole.RTL] == "HOME"
    vehicle.set_mode(vehicle.modes[ModeRole.LAND])
    msg = link.sent[-1]
    assert msg.command == M.MAV_CMD_DO_SET_MODE and (msg.param1, msg.param2) == (1.0, 4.0)
    assert vehicle.set_mode("GUIDED").finished  # ArduPilot's mode: not this autopilot's, nothing sent
    assert link.sent[-1] is msg


def test_the_leaves_fake_vehicle_uses_it(testpilot):
    fake = FakeVehicle(testpilot)
    assert fake.modes.pause == "HOLD" and fake.flavour.params_bytewise
    assert fake.set_mode("HOME") is fake.last and fake.set_mode("RTL").finished


def test_capacity_and_storage_are_its_own(testpilot):
    assert capacity_note(20, testpilot) is None
    assert "more than the Testpilot bench stores (20)" in (capacity_note(21, testpilot) or "")
    assert "(20)" in (capacity_note(21, Autopilot.ANY) or "")  # any autopilot: held to the smallest known
    assert flavour_for(testpilot).storage is STRICT


def test_a_mission_is_built_with_its_photo_and_yaw(testpilot):
    plan = build_mission([Poi(-30.07, -51.11)], BuildParameters(altitude_m=30, photo=True), testpilot,
                         (-30.07, -51.11))
    take_off, waypoint, photo, end = plan.items
    assert not plan.home_slot and take_off.command == M.MAV_CMD_NAV_TAKEOFF
    assert waypoint.param4 == 90.0 and photo == TESTPILOT.photo and end.command == M.MAV_CMD_NAV_RETURN_TO_LAUNCH


def test_its_fence_parameters(testpilot):
    fence = Geofence(max_distance_m=500.0, max_altitude_m=100.0, action=FenceAction.LAND)
    assert fence_parameters(testpilot, fence) == [("TP_FENCE_M", 500.0)]
    assert fence_switch(testpilot) == FenceSwitch("TP_FENCE_M", (0.0,))


def test_readiness_and_the_link_follow_it(testpilot):
    no_ekf = snapshot(mav_autopilot=TESTPILOT_ID, ekf_flags=None)
    assert not_ready_reason(no_ekf, 3, True) == "no EKF_STATUS_REPORT yet"
    assert link_quirks(TESTPILOT_ID).data_stream_groups is False  # its LinkQuirks: the default, none


def test_the_link_asks_for_stream_groups_by_the_quirk(testpilot):
    class Link(PilotLink):
        target_system = target_component = 1

    def asks(link):
        requests = StreamRequests()
        requests.request(link, 0.0)
        requests.request(link, 10.0)  # a second ask: the stream groups go with it where the flavour says so
        return [m for m in link.sent if m.get_type() == "REQUEST_DATA_STREAM"]

    assert asks(Link()) == []
    ardupilot = Link()
    ardupilot.mav_autopilot = M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert asks(ardupilot) != []


def test_the_cli_and_a_mission_file_take_its_name(testpilot, capsys, tmp_path):
    code = main(["plan", str(ROOT / "missions" / "survey.yaml"), "--home=-30.0732,-51.1178", "--autopilot",
                 "testpilot", "--json"])
    out = capsys.readouterr()
    assert code == 0, out.err
    planned = json.loads(out.out)
    assert planned["autopilot"] == "testpilot" and planned["items"][0]["role"] == "take-off"
    assert {i["params"][3] for i in planned["items"] if i["role"].startswith("PoI ")} == {90.0}
    mission = tmp_path / "m.yaml"
    mission.write_text((ROOT / "missions" / "survey.yaml").read_text().replace(
        "tree: ../trees/survey.yaml", f"tree: {ROOT / 'trees' / 'survey.yaml'}").replace(
        "file: path.poi", f"file: {ROOT / 'missions' / 'path.poi'}") + "autopilot: testpilot\n")
    assert main(["check", str(mission)]) == 0, capsys.readouterr().err


def test_the_cli_refuses_it_once_unregistered(capsys):
    assert main(["plan", str(ROOT / "missions" / "survey.yaml"), "--autopilot", "testpilot"]) == 2
    assert "invalid choice: 'testpilot'" in capsys.readouterr().err


def test_a_flavour_keyed_on_the_vehicle_class(wings):
    plane, copter = PilotLink(M.MAV_TYPE_FIXED_WING), PilotLink(M.MAV_TYPE_QUADROTOR)
    plane.mav_autopilot = copter.mav_autopilot = M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert Vehicle(plane).flavour is wings and Vehicle(plane).modes.pause == "LOITER"
    assert Vehicle(copter).flavour.label == "ArduCopter" and Vehicle(copter).modes.pause == "BRAKE"
    assert flavour_for(Autopilot.ARDUPILOT).label == "ArduCopter"  # no HEARTBEAT yet: the autopilot's first
    assert autopilot_names() == ("ardupilot", "px4")  # one name, two flavours
    assert FakeVehicle(Autopilot.ARDUPILOT, M.MAV_TYPE_FIXED_WING).modes.arm == "FBWA"


def test_mode_roles_by_enum():
    roles = flavour_for(Autopilot.PX4).roles
    assert [roles[r] for r in ModeRole] == ["LOITER", "MISSION", "RTL", "LAND", "LOITER"]
    assert roles[ModeRole("rtl")] == "RTL" and roles.second_ack_s == 0.3


def test_the_link_knows_an_autopilot_not_a_vehicle_class():
    """The link's quirks are by HEARTBEAT.autopilot: a second flavour of an autopilot has its first's, or is refused
    (and nothing of it is kept)."""
    odd = Flavour(name="ardupilot", mav_autopilot=M.MAV_AUTOPILOT_ARDUPILOTMEGA, label="odd",
                  vehicle_classes=frozenset({VehicleClass.ROVER}), roles=WINGS.roles)
    with pytest.raises(ValueError, match="other link quirks"):
        register(odd)
    assert link_quirks(M.MAV_AUTOPILOT_ARDUPILOTMEGA).data_stream_groups
    assert flavour_of(M.MAV_AUTOPILOT_ARDUPILOTMEGA, M.MAV_TYPE_GROUND_ROVER) is ARDUCOPTER


def test_a_second_flavour_unregistered_leaves_the_first_whole(wings):
    unregister(wings)
    try:
        assert link_quirks(M.MAV_AUTOPILOT_ARDUPILOTMEGA).data_stream_groups
        assert flavour_of(M.MAV_AUTOPILOT_ARDUPILOTMEGA, M.MAV_TYPE_FIXED_WING) is ARDUCOPTER
        assert autopilot_names() == ("ardupilot", "px4")
    finally:
        register(wings)


def test_one_name_is_one_autopilot():
    for name, number in (("ardupilot", M.MAV_AUTOPILOT_PX4), ("px5", M.MAV_AUTOPILOT_PX4)):
        clash = Flavour(name=name, mav_autopilot=number, label="clash", vehicle_classes=frozenset({VehicleClass.BOAT}),
                        roles=WINGS.roles, link=link_quirks(number))
        with pytest.raises(ValueError, match=r"one name is one HEARTBEAT\.autopilot"):
            register(clash)
    assert autopilot_names() == ("ardupilot", "px4")
