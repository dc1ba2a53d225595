"""The reader thread outlives any message: odd answers and handler bugs end one exchange, never the link."""

import logging
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from executive.mavlink.commands import CommandResult
from executive.mavlink.link import MavlinkLink
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferResult
from executive.vehicle.mavlink_vehicle import Vehicle
from tests.peer import PeerAutopilot

pytestmark = pytest.mark.timeout(30)


class OddAutopilot(PeerAutopilot):
    """Answers ARM with a MAV_RESULT no dialect defines, an upload with an unknown MISSION_ACK type, and streams
    SYS_STATUS with a counter in its battery field, so a test can see telemetry still flowing."""

    heartbeat_period_s = 0.05

    def __init__(self, arm_result=42, mission_ack_type=77):
        self.arm_result = arm_result
        self.mission_ack_type = mission_ack_type
        self.counter = 0
        super().__init__()

    def on_heartbeat_time(self):
        self.counter = self.counter % 100 + 1
        self.me.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                               M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, M.MAV_STATE_STANDBY)
        self.me.sys_status_send(0, 0, 0, 0, 12100, 150, self.counter, 0, 0, 0, 0, 0, 0)

    def on_message(self, m):
        if m.get_type() == "COMMAND_LONG" and m.command == M.MAV_CMD_COMPONENT_ARM_DISARM:
            self.me.command_ack_send(m.command, self.arm_result, 0, 0, m.get_srcSystem(), m.get_srcComponent())
        elif m.get_type() == "COMMAND_LONG" and m.command == M.MAV_CMD_DO_SET_MODE:
            self.me.command_ack_send(m.command, M.MAV_RESULT_ACCEPTED, 0, 0, m.get_srcSystem(),
                                     m.get_srcComponent())
        elif m.get_type() == "MISSION_COUNT":
            self.me.mission_ack_send(m.get_srcSystem(), m.get_srcComponent(), self.mission_ack_type,
                                     m.mission_type)


@pytest.fixture
def peer():
    p = OddAutopilot()
    yield p
    p.close()


@pytest.fixture
def link(peer):
    lk = MavlinkLink(LinkConfig(url=peer.url))
    lk.open()
    assert lk.wait_autopilot(5)
    yield lk
    lk.close()


def _wait(cond, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.01)
    return False


def assert_alive(link, peer):
    """The reader still reads: new SYS_STATUS values arrive, and a command still gets its answer."""
    assert link._thread is not None and link._thread.is_alive()
    seen = set()
    end = time.monotonic() + 3
    while len(seen) < 4 and time.monotonic() < end:
        seen.add(link.store.snapshot().battery_remaining_pct)
        time.sleep(0.01)
    assert len(seen) >= 4, f"telemetry stopped: {seen}"
    mode = Vehicle(link).command(M.MAV_CMD_DO_SET_MODE, 1, 4, timeout_s=0.5, retries=2)
    assert _wait(lambda: mode.finished) and mode.accepted


def test_an_unknown_mav_result_on_arm_is_a_failure_and_the_link_lives(peer, link, caplog):
    arm = Vehicle(link).arm()
    assert _wait(lambda: arm.finished)
    assert arm.result is CommandResult.FAILED
    assert any("42" in r.getMessage() for r in caplog.records if r.levelno == logging.WARNING)
    assert link.internal_errors == 0  # an odd value is no bug: nothing was caught
    assert_alive(link, peer)


def test_an_unknown_mission_ack_type_ends_the_upload_and_the_link_lives(peer, link):
    up = Vehicle(link).upload_mission([MissionItem(M.MAV_CMD_NAV_WAYPOINT)] * 3)
    assert _wait(lambda: up.finished)
    assert up.outcome is TransferResult.ERROR
    assert link.internal_errors == 0
    assert_alive(link, peer)


def test_a_command_ack_for_a_command_nobody_sent_changes_nothing(peer, link):
    req = Vehicle(link).command(M.MAV_CMD_DO_SET_MODE, 1, 4, timeout_s=0.5, retries=2)
    for result in (M.MAV_RESULT_ACCEPTED, 200):
        peer.me.command_ack_send(M.MAV_CMD_NAV_LAND, result, 0, 0, 1, 191)
    assert _wait(lambda: req.finished) and req.accepted
    assert link.internal_errors == 0
    assert_alive(link, peer)


class Raising:
    """A handler with a bug: raises on the first message (or timer) it sees."""

    def __init__(self, on):
        self.on = on
        self.finished = False
        self.aborted = None

    def on_message(self, msg, now):
        if self.on == "message":
            raise KeyError("a bug")

    def on_timer(self, now):
        if self.on == "timer":
            raise ZeroDivisionError("another bug")

    def abort(self, reason, now):
        self.aborted = reason
        self.finished = True


@pytest.mark.parametrize("on", ["message", "timer"])
def test_a_handler_that_raises_ends_its_own_exchange_only(peer, link, caplog, on):
    bystander = Vehicle(link).command(M.MAV_CMD_DO_SET_MODE, 1, 4, timeout_s=2.0, retries=2)
    bad = Raising(on)
    link.add_handler(bad)
    assert _wait(lambda: bad.finished)
    assert bad.aborted.startswith("internal error on") and ("KeyError" in bad.aborted or "ZeroDivision" in bad.aborted)
    assert link.internal_errors >= 1
    assert [r for r in caplog.records if r.levelno == logging.ERROR and "Raising" in r.getMessage()]
    assert _wait(lambda: bystander.finished) and bystander.accepted  # the other exchange went on
    assert_alive(link, peer)


def test_a_command_whose_handler_raises_ends_with_an_internal_error(peer, link, monkeypatch):
    from executive.mavlink import commands
    monkeypatch.setattr(commands.CommandResult, "from_ack", classmethod(lambda cls, v: 1 / 0))
    arm = Vehicle(link).arm()
    assert _wait(lambda: arm.finished)
    assert arm.result is CommandResult.INTERNAL_ERROR and "ZeroDivisionError" in arm.detail
    monkeypatch.undo()
    assert_alive(link, peer)


def test_a_transfer_whose_handler_raises_ends_with_an_internal_error(peer, link, monkeypatch):
    from executive.mavlink import mission_transfer
    monkeypatch.setattr(mission_transfer.TransferResult, "from_mav", classmethod(lambda cls, v: {}["x"]))
    up = Vehicle(link).upload_mission([MissionItem(M.MAV_CMD_NAV_WAYPOINT)] * 3)
    assert _wait(lambda: up.finished)
    assert up.outcome is TransferResult.INTERNAL_ERROR and "KeyError" in up.detail
    assert not link.transfers.busy  # the queue is free for the next transfer
    monkeypatch.undo()
    assert_alive(link, peer)
    # The autopilot was told the upload is over.
    assert any(m.type == M.MAV_MISSION_OPERATION_CANCELLED for m in peer.of_type("MISSION_ACK"))


def test_a_telemetry_fold_that_raises_is_logged_once_and_reading_goes_on(peer, link, caplog, monkeypatch):
    real = link.store.update

    def update(msg):
        if msg.get_type() == "HEARTBEAT":
            raise RuntimeError("a bug in the fold")
        real(msg)

    monkeypatch.setattr(link.store, "update", update)
    assert _wait(lambda: link.internal_errors >= 5)
    logged = [r for r in caplog.records if r.levelno == logging.ERROR and "internal error" in r.getMessage()]
    assert len(logged) == 1 and "HEARTBEAT" in logged[0].getMessage()
    monkeypatch.setattr(link.store, "update", real)
    assert_alive(link, peer)
