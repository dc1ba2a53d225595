"""The link against a real MAVLink peer over UDP loopback (a pymavlink autopilot)."""

import time
from itertools import pairwise

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.mavlink.link import MavlinkLink
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.streams import ARDUPILOT_DATA_STREAMS_HZ, STREAMS_HZ
from executive.vehicle.mavlink_vehicle import Vehicle
from tests.peer import PeerAutopilot

M = mavlink2


class TwoVehicles(PeerAutopilot):
    """sysid 1 (ArduCopter) and, on the same socket, an unrelated sysid 2."""

    heartbeat_period_s = 0.2

    def __init__(self):
        super().__init__()
        self.other = M.MAVLink(self.conn, srcSystem=2, srcComponent=1)

    def on_heartbeat_time(self):
        self.me.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                               M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, M.MAV_STATE_STANDBY)
        self.me.sys_status_send(0, 0, 0, 0, 12100, 150, 87, 0, 0, 0, 0, 0, 0)
        # Another vehicle on the same link: armed, in AUTO, nearly empty.
        self.other.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                  M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED,
                                  3, M.MAV_STATE_ACTIVE)
        self.other.sys_status_send(0, 0, 0, 0, 9000, 2000, 3, 0, 0, 0, 0, 0, 0)
        self.other.global_position_int_send(0, 10, 10, 0, 0, 0, 0, 0, 0)


@pytest.fixture
def peer():
    p = TwoVehicles()
    yield p
    p.close()


@pytest.fixture
def link(peer):
    lk = MavlinkLink(LinkConfig(url=f"udpout:127.0.0.1:{peer.port}"))
    lk.open()
    assert lk.wait_autopilot(5)
    yield lk
    lk.close()


def _wait(cond, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return False


def test_discovers_the_autopilot(link):
    assert (link.target_system, link.target_component, link.mav_autopilot) == (1, 1, M.MAV_AUTOPILOT_ARDUPILOTMEGA)


def test_other_systems_never_change_the_snapshot(peer, link):
    assert _wait(lambda: link.store.snapshot().battery_remaining_pct == 87)
    time.sleep(0.6)  # several rounds of sysid 2 traffic
    s = link.store.snapshot()
    assert (s.battery_remaining_pct, s.battery_voltage_v, s.armed, s.mode) == (87, 12.1, False, "GUIDED")
    assert s.lat_deg is None


def test_target_system_setting_picks_the_vehicle(peer):
    lk = MavlinkLink(LinkConfig(url=f"udpout:127.0.0.1:{peer.port}", target_system=2))
    lk.open()
    try:
        assert lk.wait_autopilot(5)
        assert lk.target_system == 2
        assert _wait(lambda: lk.store.snapshot().battery_remaining_pct == 3)
        assert lk.store.snapshot().armed
    finally:
        lk.close()


def test_asks_for_every_stream(peer, link):
    """SET_MESSAGE_INTERVAL first; REQUEST_DATA_STREAM only when streams still do not flow."""
    assert _wait(lambda: peer.of_type("COMMAND_LONG"))
    first = time.monotonic()
    assert _wait(lambda: len(peer.of_type("REQUEST_DATA_STREAM")) >= len(ARDUPILOT_DATA_STREAMS_HZ))
    assert time.monotonic() - first > 1.0  # this peer never streams: the fallback came on a later round
    intervals = {int(m.param1): m.param2 for m in peer.of_type("COMMAND_LONG")
                 if m.command == M.MAV_CMD_SET_MESSAGE_INTERVAL}
    assert set(STREAMS_HZ) <= set(intervals)
    assert intervals[M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT] == pytest.approx(1e5)
    assert any(m.command == M.MAV_CMD_REQUEST_MESSAGE and int(m.param1) == M.MAVLINK_MSG_ID_HOME_POSITION
               for m in peer.of_type("COMMAND_LONG"))
    assert all(m.target_system == 1 for m in peer.of_type("COMMAND_LONG"))


def test_heartbeat_out_at_1hz_as_a_companion_computer(peer, link):
    time.sleep(2.6)
    hbs = [(t, m) for t, m in peer.received if m.get_type() == "HEARTBEAT"]
    assert 2 <= len(hbs) <= 4
    _t, m = hbs[-1]
    assert m.type == M.MAV_TYPE_ONBOARD_CONTROLLER and m.autopilot == M.MAV_AUTOPILOT_INVALID
    assert m.get_srcComponent() == M.MAV_COMP_ID_ONBOARD_COMPUTER
    gaps = [b[0] - a[0] for a, b in pairwise(hbs)]
    assert all(0.8 < g < 1.3 for g in gaps), gaps
    assert m.get_msgbuf()[0] == 0xFD  # MAVLink 2 on the wire


def test_command_ack_and_retry(peer, link):
    v = Vehicle(link)
    req = v.command(M.MAV_CMD_DO_SET_MODE, 1, 4, timeout_s=0.2, retries=2)
    assert _wait(lambda: req.finished)
    from executive.mavlink.commands import CommandResult
    assert req.result is CommandResult.TIMEOUT  # this peer never answers commands
    tries = [m for m in peer.of_type("COMMAND_LONG") if m.command == M.MAV_CMD_DO_SET_MODE]
    assert [m.confirmation for m in tries] == [0, 1, 2]


def test_link_loss_is_noticed(peer):
    lk = MavlinkLink(LinkConfig(url=f"udpout:127.0.0.1:{peer.port}", link_timeout_s=0.6))
    lk.open()
    try:
        assert lk.wait_autopilot(5)
        # The heartbeat that found the autopilot is in the store before wait_autopilot() returns.
        first = lk.store.snapshot()
        assert first.link_ok and first.heartbeats >= 1 and first.link_outages == 0
        peer.stop.set()
        assert _wait(lambda: not lk.store.snapshot().link_ok, 3)
        assert _wait(lambda: lk.store.snapshot().link_outages == 1, 1)
    finally:
        lk.close()


class Muted(PeerAutopilot):
    """Heartbeats, and nothing else, until muted."""

    heartbeat_period_s = 0.2

    def __init__(self):
        super().__init__()
        self.muted = False

    def on_heartbeat_time(self):
        if not self.muted:
            super().on_heartbeat_time()


@pytest.mark.slow
@pytest.mark.timeout(30)
def test_a_link_lost_and_back_asks_for_every_stream_again(caplog):
    """The link acts on its one state's changes: lost, it forgets what it has asked for; back, it asks again, also
    for a stream it had given up on (asked STREAM_REQUEST_ATTEMPTS times, never sent)."""
    from executive.mavlink.streams import STREAM_REQUEST_ATTEMPTS
    caplog.set_level("INFO", logger="bt_exec.link")
    peer = Muted()
    lk = MavlinkLink(LinkConfig(url=peer.url, link_timeout_s=0.6))
    lk.open()
    position = M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT

    def asks():
        return sum(1 for m in peer.of_type("COMMAND_LONG")
                   if m.command == M.MAV_CMD_SET_MESSAGE_INTERVAL and m.param1 == position)

    try:
        assert lk.wait_autopilot(5)
        assert _wait(lambda: asks() == STREAM_REQUEST_ATTEMPTS, 8)
        peer.muted = True
        assert _wait(lambda: lk.store.snapshot().link_outages == 1, 3)
        peer.muted = False
        assert _wait(lambda: asks() == STREAM_REQUEST_ATTEMPTS + 1, 3)
        assert lk.store.snapshot().link_ok
    finally:
        lk.close()
        peer.close()
    said = [r.getMessage() for r in caplog.records if r.name == "bt_exec.link"]
    assert "autopilot heartbeat lost" in said and "autopilot heartbeat back: asking for telemetry again" in said


def test_replies_to_another_ground_station_are_not_ours(peer, link):
    """A COMMAND_ACK or MISSION_REQUEST addressed to QGroundControl (255/190) is ignored."""
    from executive.mavlink.mission_items import MissionItem
    v = Vehicle(link)
    req = v.command(M.MAV_CMD_DO_SET_MODE, 1, 4, timeout_s=0.5, retries=0)
    up = v.upload_mission([MissionItem(16)] * 3)
    peer.me.command_ack_send(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED, 0, 0, 255, 190)
    peer.me.mission_request_int_send(255, 190, 0, 0)
    peer.me.mission_ack_send(255, 190, M.MAV_MISSION_NO_SPACE, 0)
    time.sleep(0.3)
    assert not req.finished and up.outcome is None and up.done_items == 0
    peer.me.command_ack_send(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_ACCEPTED, 0, 0, 1, 191)
    assert _wait(lambda: req.finished)
    assert req.accepted
    up.cancel()


def test_no_fallback_when_streams_flow(make_sim, connect):
    from tests.conftest import read_trace, sim_url
    sim = make_sim()
    connect(sim_url(sim))
    time.sleep(2.5)
    kinds = {r["type"] for r in read_trace(sim.trace_path) if r.get("dir") == "in"}
    assert "REQUEST_DATA_STREAM" not in kinds and "COMMAND_LONG" in kinds


class _Link:
    """What StreamRequests uses of a link: who to ask, how to send, and the telemetry so far."""

    def __init__(self, position=True):
        from executive.mavlink.telemetry import TelemetryStore
        self.mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=191)
        self.target_system, self.target_component, self.mav_autopilot = 1, 1, mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA
        self.sent = []
        self.store = TelemetryStore()
        if position:
            self.fix()

    def fix(self):
        self.store.update(mavlink2.MAVLink_global_position_int_message(1000, -300720000, -511200000, 70_000, 0,
                                                                       0, 0, 0, 0))

    def send(self, msg):
        self.sent.append(msg)


def test_home_position_is_asked_for_until_the_autopilot_can_have_a_home(caplog):
    """Issue 31: 'autopilot does not send HOME_POSITION when asked' came 6 s after connecting, at every speed-up,
    while the autopilot (ArduPilot, PX4, the simulator: 40 s of GPS delay) sends it only once it has a home, set
    at its first position fix. Until it has a position, asking does not count toward giving up."""
    import logging

    from executive.mavlink.streams import STREAM_REQUEST_ATTEMPTS, STREAM_REQUEST_PERIOD_S, StreamRequests
    caplog.set_level(logging.INFO, logger="bt_exec.link")
    link, streams = _Link(position=False), StreamRequests()
    home = mavlink2.MAVLINK_MSG_ID_HOME_POSITION
    now = 0.0
    for _ in range(20):  # 40 s without a fix
        streams.request(link, now)
        now += STREAM_REQUEST_PERIOD_S
    assert "does not send HOME_POSITION" not in caplog.text
    asked = [m for m in link.sent if getattr(m, "command", None) == mavlink2.MAV_CMD_REQUEST_MESSAGE
             and int(m.param1) == home]
    assert len(asked) == 20  # asked at every period meanwhile
    assert "does not send GPS_RAW_INT" in caplog.text  # the others are given up on as before
    link.fix()
    for _ in range(STREAM_REQUEST_ATTEMPTS + 1):  # a fix, and still no home after three more asks: given up
        streams.request(link, now)
        now += STREAM_REQUEST_PERIOD_S
    assert "does not send HOME_POSITION when asked" in caplog.text


def test_a_home_position_asked_for_again_while_homeless_also_asks_for_ardupilots_stream_groups():
    """Every other stream came at once; only HOME_POSITION is missing while ArduCopter has no position. Its second
    ask is still a second ask: REQUEST_DATA_STREAM goes too, whose rates ArduPilot keeps as SRn_* parameters, so
    that after a reboot it streams again at once and the reboot is seen (tests/sitl/test_reboot.py failed without
    it: nothing came for the stream timeout's 5 s, and the time since boot heard then had passed the last one)."""
    from executive.mavlink.streams import STREAM_REQUEST_PERIOD_S, StreamRequests
    link, streams = _Link(position=False), StreamRequests()
    for mid in STREAMS_HZ:
        if mid != mavlink2.MAVLINK_MSG_ID_HOME_POSITION:
            streams.seen(mid, 0.0)
    streams.request(link, 0.0)
    assert not [m for m in link.sent if m.get_type() == "REQUEST_DATA_STREAM"]  # the first ask: no groups yet
    streams.request(link, STREAM_REQUEST_PERIOD_S)
    assert [m for m in link.sent if m.get_type() == "REQUEST_DATA_STREAM"]


def test_a_stream_that_stopped_is_asked_for_again_and_only_that_one():
    """An autopilot that rebooted without the link dropping (or another GCS changing its rates) stops streaming
    what was asked for; its heartbeat goes on. Each stream silent for 5 s, or five of its periods, is asked again."""
    from executive.mavlink.streams import StreamRequests

    link, streams = _Link(), StreamRequests()
    for mid in STREAMS_HZ:
        streams.seen(mid, 0.0)
    streams.request(link, 1.0)
    assert link.sent == []
    streams.seen(mavlink2.MAVLINK_MSG_ID_SYS_STATUS, 6.0)  # this one still flows
    streams.request(link, 7.0)
    asked = {int(m.param1) for m in link.sent if m.command == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL}
    slow = {mid for mid, hz in STREAMS_HZ.items() if 5 / hz > 7.0}  # HOME_POSITION at 0.5 Hz: 10 s
    assert asked == set(STREAMS_HZ) - {mavlink2.MAVLINK_MSG_ID_SYS_STATUS} - slow and slow
