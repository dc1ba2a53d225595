"""The vehicle interface: what goes on the wire for each call, per autopilot flavour."""

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from executive.telemetry import FLAVOUR_ARDUPILOT, FLAVOUR_PX4, TelemetryStore
from executive.vehicle import RELINQUISHED, Vehicle


class RecordingLink:
    """Just enough of MavlinkLink: an encoder, a send that records, and handler registration."""

    def __init__(self, flavour):
        self.flavour = flavour
        self.mav = M.MAVLink(None, srcSystem=1, srcComponent=191)
        self.target_system, self.target_component = 1, 1
        self.vehicle_type = M.MAV_TYPE_QUADROTOR
        self.store = TelemetryStore()
        self.sent, self.handlers = [], []

    def send(self, msg):
        self.sent.append(msg)

    def add_handler(self, h):
        self.handlers.append(h)

    def notify(self):
        pass

    def addressed_to_us(self, msg):
        return True


@pytest.mark.parametrize("flavour, mode, params", [
    (FLAVOUR_ARDUPILOT, "GUIDED", (1, 4, 0)),
    (FLAVOUR_ARDUPILOT, "AUTO", (1, 3, 0)),
    (FLAVOUR_PX4, "MISSION", (29, 4, 4)),  # custom-mode flag + auto flags; main AUTO, sub MISSION
    (FLAVOUR_PX4, "LOITER", (29, 4, 3)),
])
def test_set_mode_encodes_do_set_mode(flavour, mode, params):
    link = RecordingLink(flavour)
    Vehicle(link).set_mode(mode)
    msg = link.sent[-1]
    assert msg.get_type() == "COMMAND_LONG" and msg.command == M.MAV_CMD_DO_SET_MODE
    assert (msg.param1, msg.param2, msg.param3) == params
    assert (msg.target_system, msg.target_component) == (1, 1)


def test_mode_roles_per_flavour():
    assert Vehicle(RecordingLink(FLAVOUR_ARDUPILOT)).modes.arm == "GUIDED"
    assert Vehicle(RecordingLink(FLAVOUR_PX4)).modes.mission == "MISSION"
    assert Vehicle(RecordingLink(FLAVOUR_ARDUPILOT)).has_home_slot
    assert not Vehicle(RecordingLink(FLAVOUR_PX4)).has_home_slot


def test_an_unknown_mode_is_refused_without_sending():
    link = RecordingLink(FLAVOUR_ARDUPILOT)
    req = Vehicle(link).set_mode("WARP")
    assert req.finished and req.result == M.MAV_RESULT_UNSUPPORTED and link.sent == []


def test_commanded_mode_follows_the_ack():
    link = RecordingLink(FLAVOUR_ARDUPILOT)
    v = Vehicle(link)
    req = v.set_mode("GUIDED")
    assert v.mode_state() == (None, "GUIDED")
    req.on_message(M.MAVLink_command_ack_message(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED, 0, 0, 1, 191), 0.0)
    assert v.mode_state() == ("GUIDED", None)
    req = v.set_mode("AUTO")
    req.on_message(M.MAVLink_command_ack_message(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_FAILED, 0, 0, 1, 191), 0.0)
    assert v.mode_state() == ("GUIDED", None)  # a refused change is not what we commanded


def test_arm_disarm_and_start():
    link = RecordingLink(FLAVOUR_ARDUPILOT)
    v = Vehicle(link)
    v.arm()
    v.disarm()
    v.start_mission()
    got = [(m.command, m.param1, m.param2) for m in link.sent]
    assert got == [(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0), (M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0),
                   (M.MAV_CMD_MISSION_START, 0, 0)]


def test_after_relinquish_nothing_is_sent():
    link = RecordingLink(FLAVOUR_ARDUPILOT)
    v = Vehicle(link)
    v.relinquish("pilot switched to LOITER")
    assert v.arm().result == RELINQUISHED
    assert v.set_mode("RTL").result == RELINQUISHED
    assert v.upload_mission([]) is None
    assert link.sent == [] and not v.in_control
