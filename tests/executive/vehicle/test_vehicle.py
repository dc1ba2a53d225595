"""The vehicle interface: what goes on the wire for each call, per autopilot."""

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from executive.autopilots.identity import Autopilot
from executive.mavlink.commands import CommandResult
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferQueue, TransferResult
from executive.mavlink.telemetry import TelemetryStore
from executive.vehicle.mavlink_vehicle import Vehicle
from tests.fakes import FakeEndpoint


class RecordingLink(FakeEndpoint):
    """Just enough of MavlinkLink for the vehicle: an endpoint, the autopilot found, a store and the queue."""

    def __init__(self, autopilot):
        super().__init__()
        self.mav_autopilot = {Autopilot.ARDUPILOT: M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                              Autopilot.PX4: M.MAV_AUTOPILOT_PX4}[autopilot]
        self.vehicle_type = M.MAV_TYPE_QUADROTOR
        self.store = TelemetryStore()
        self.transfers = TransferQueue()

    def addressed_to_us(self, msg):
        return True


@pytest.mark.parametrize("autopilot, mode, params", [
    (Autopilot.ARDUPILOT, "GUIDED", (1, 4, 0)),
    (Autopilot.ARDUPILOT, "AUTO", (1, 3, 0)),
    (Autopilot.PX4, "MISSION", (29, 4, 4)),  # custom-mode flag + auto flags; main AUTO, sub MISSION
    (Autopilot.PX4, "LOITER", (29, 4, 3)),
])
def test_set_mode_encodes_do_set_mode(autopilot, mode, params):
    link = RecordingLink(autopilot)
    Vehicle(link).set_mode(mode)
    msg = link.sent[-1]
    assert msg.get_type() == "COMMAND_LONG" and msg.command == M.MAV_CMD_DO_SET_MODE
    assert (msg.param1, msg.param2, msg.param3) == params
    assert (msg.target_system, msg.target_component) == (1, 1)


def test_mode_roles_per_autopilot():
    assert Vehicle(RecordingLink(Autopilot.ARDUPILOT)).modes.arm == "GUIDED"
    assert Vehicle(RecordingLink(Autopilot.PX4)).modes.mission == "MISSION"
    assert Vehicle(RecordingLink(Autopilot.ARDUPILOT)).flavour.storage.home_slot
    assert not Vehicle(RecordingLink(Autopilot.PX4)).flavour.storage.home_slot


def test_an_unknown_mode_is_refused_without_sending():
    link = RecordingLink(Autopilot.ARDUPILOT)
    req = Vehicle(link).set_mode("WARP")
    assert req.finished and req.result == M.MAV_RESULT_UNSUPPORTED and link.sent == []


def test_commanded_mode_follows_the_ack():
    link = RecordingLink(Autopilot.ARDUPILOT)
    v = Vehicle(link)
    req = v.set_mode("GUIDED")
    assert v.mode_state() == (None, "GUIDED")
    req.on_message(M.MAVLink_command_ack_message(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED, 0, 0, 1, 191), 0.0)
    assert v.mode_state() == ("GUIDED", None)
    req = v.set_mode("AUTO")
    req.on_message(M.MAVLink_command_ack_message(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_FAILED, 0, 0, 1, 191), 0.0)
    assert v.mode_state() == ("GUIDED", None)  # a refused change is not what we commanded


def test_arm_disarm_and_start():
    link = RecordingLink(Autopilot.ARDUPILOT)
    v = Vehicle(link)
    v.arm()
    v.disarm()
    v.start_mission()
    got = [(m.command, m.param1, m.param2) for m in link.sent]
    assert got == [(M.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0), (M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0),
                   (M.MAV_CMD_MISSION_START, 0, 0)]


def test_after_relinquish_nothing_is_sent():
    link = RecordingLink(Autopilot.ARDUPILOT)
    v = Vehicle(link)
    v.relinquish("pilot switched to LOITER")
    assert v.arm().result is CommandResult.NOT_IN_CONTROL
    assert v.set_mode("RTL").result is CommandResult.NOT_IN_CONTROL
    up = v.upload_mission([MissionItem(16)])
    down = v.download_mission()
    # The same refused answer as commands: finished at once, never sent, downloads included.
    assert up.finished and up.outcome is TransferResult.NOT_IN_CONTROL and not up.ok
    assert down.finished and down.outcome is TransferResult.NOT_IN_CONTROL and down.items == []
    assert link.sent == [] and not v.in_control


def test_one_transfer_at_a_time_on_a_link():
    link = RecordingLink(Autopilot.ARDUPILOT)
    v = Vehicle(link, clock=lambda: 0.0)
    first = v.upload_mission([MissionItem(16)] * 2)
    second = v.download_mission()
    assert [m.get_type() for m in link.sent] == ["MISSION_COUNT"]  # the download waits
    first.cancel()
    assert first.outcome is TransferResult.CANCELLED
    assert [m.get_type() for m in link.sent] == ["MISSION_COUNT", "MISSION_ACK", "MISSION_REQUEST_LIST"]
    assert not second.finished


def test_a_queued_transfer_cancelled_before_it_began_sends_nothing():
    link = RecordingLink(Autopilot.ARDUPILOT)
    v = Vehicle(link, clock=lambda: 0.0)
    v.upload_mission([MissionItem(16)])
    queued = v.download_mission()
    queued.cancel()
    assert queued.outcome is TransferResult.CANCELLED
    assert [m.get_type() for m in link.sent] == ["MISSION_COUNT"]


@pytest.mark.parametrize("items, words", [
    ([MissionItem(16, current=1), MissionItem(16), MissionItem(16, current=1)], "items 0, 2 are all marked current"),
    ([MissionItem(16), MissionItem(16, mission_type=1)], "item 1 has mission_type 1"),
])
def test_an_upload_is_checked_before_the_first_byte(items, words):
    link = RecordingLink(Autopilot.ARDUPILOT)
    up = Vehicle(link).upload_mission(items)
    assert up.finished and up.outcome is TransferResult.INVALID_MISSION and words in up.detail
    assert link.sent == []


def _ack(command, result):
    msg = M.MAVLink(None, srcSystem=1, srcComponent=1).command_ack_encode(command, result, 0, 0, 1, 191)
    return msg


@pytest.mark.parametrize("second, expected", [
    (M.MAV_RESULT_TEMPORARILY_REJECTED, "TEMPORARILY_REJECTED"),  # PX4: "Switching to Position is not available"
    (M.MAV_RESULT_ACCEPTED, "ACCEPTED"),
    (None, "ACCEPTED"),  # no second answer within the window: the first stands
])
def test_px4s_second_ack_for_a_mode_change_decides(second, expected):
    link = RecordingLink(Autopilot.PX4)
    req = Vehicle(link, clock=lambda: 0.0).set_mode("MISSION")
    req.on_message(_ack(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED), 0.0)
    assert not req.finished  # ACCEPTED is provisional on PX4
    if second is not None:
        req.on_message(_ack(M.MAV_CMD_DO_SET_MODE, second), 0.01)
    else:
        req.on_timer(0.1)
        assert not req.finished
        req.on_timer(0.5)
    assert req.finished and req.result.name == expected


def test_px4s_refusal_arriving_before_its_accepted_decides():
    # PX4 answers from two threads; on a loaded 2-core CI machine the refusal once came first.
    link = RecordingLink(Autopilot.PX4)
    req = Vehicle(link, clock=lambda: 0.0).set_mode("MISSION")
    req.on_message(_ack(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_TEMPORARILY_REJECTED), 0.0)
    assert req.finished and req.result is CommandResult.TEMPORARILY_REJECTED
    req.on_message(_ack(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED), 0.01)
    assert req.result is CommandResult.TEMPORARILY_REJECTED


def test_on_ardupilot_the_first_ack_decides():
    link = RecordingLink(Autopilot.ARDUPILOT)
    req = Vehicle(link).set_mode("AUTO")
    req.on_message(_ack(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED), 0.0)
    assert req.finished and req.accepted
