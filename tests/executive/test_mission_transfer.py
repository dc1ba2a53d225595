"""The executive's mission client against two autopilot sides: the simulator and MAVSDK's MissionRawServer."""

import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.autopilots.storage import ARDUPILOT, STRICT, compare_readback, storage_for
from executive.mavlink.mission_items import MissionItem, home_placeholder
from executive.mavlink.mission_transfer import TransferResult, TransferTimeouts
from executive.vehicle.mavlink_vehicle import Vehicle
from tests.conftest import read_trace, sim_url
from tests.peer import PeerAutopilot

M = mavlink2


def _items(n, home_slot=True):
    items = [MissionItem.at(M.MAV_CMD_NAV_WAYPOINT, -30.07 - i * 1e-5, -51.12 + i * 2e-5, 40 + i % 7,
                            param1=i % 3, param2=2.0)
             for i in range(n)]
    if home_slot:
        items[0] = home_placeholder()
    return items


def _wait(transfer, timeout=30):
    end = time.monotonic() + timeout
    while not transfer.finished and time.monotonic() < end:
        time.sleep(0.005)
    assert transfer.finished, f"{transfer.kind} still in step {transfer.step}"
    return transfer


@pytest.mark.parametrize("n", [1, 10, 500])
def test_upload_and_read_back_against_the_simulator(make_sim, connect, n):
    sim = make_sim()
    v = Vehicle(connect(sim_url(sim)))
    items = _items(n)
    up = _wait(v.upload_mission(items))
    assert up.outcome is TransferResult.ACCEPTED and up.done_items == n
    down = _wait(v.download_mission())
    assert down.ok and len(down.items) == n
    assert compare_readback(items, down.items, ARDUPILOT) is None
    # ArduPilot's rule: seq 0 holds home, whatever was sent there.
    assert down.items[0].x == round(sim.model.cfg.home_lat * 1e7)


@pytest.fixture
def mavsdk_autopilot():
    """MAVSDK in the autopilot role, with its MissionRawServer."""
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw_server import MissionRawServer
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
    m.add_any_connection(f"udpin://127.0.0.1:{port}")
    server = MissionRawServer(m.server_component())
    incoming = []
    server.subscribe_incoming_mission(lambda result, plan, _ud: incoming.append((result, plan)))
    yield port, incoming
    m.destroy()


@pytest.mark.parametrize("n", [1, 10, 500])
def test_upload_and_read_back_against_mavsdk(mavsdk_autopilot, connect, n):
    port, incoming = mavsdk_autopilot
    link = connect(f"udpout:127.0.0.1:{port}")
    v = Vehicle(link)
    assert not storage_for(v.autopilot).home_slot  # MAVSDK's server is not ArduPilot: no home slot
    items = _items(n, home_slot=False)
    up = _wait(v.upload_mission(items))
    assert up.outcome is TransferResult.ACCEPTED
    end = time.monotonic() + 5
    while not incoming and time.monotonic() < end:
        time.sleep(0.01)
    result, plan = incoming[-1]
    assert result.name == "SUCCESS" and len(plan.mission_items) == n
    got = plan.mission_items
    assert [(g.seq, g.command, g.x, g.y) for g in got] == [(i, it.command, it.x, it.y) for i, it in enumerate(items)]
    down = _wait(v.download_mission())
    assert down.ok and compare_readback(items, down.items, STRICT) is None
    assert [d.param1 for d in down.items] == [it.param1 for it in items]


def test_nack_no_space(make_sim, connect):
    sim = make_sim(faults=["nack:no_space"])
    up = _wait(Vehicle(connect(sim_url(sim))).upload_mission(_items(5)))
    assert up.outcome is TransferResult.NO_SPACE


def test_over_capacity_is_refused(make_sim, connect):
    sim = make_sim(capacity=50)
    up = _wait(Vehicle(connect(sim_url(sim))).upload_mission(_items(51)))
    assert up.outcome is TransferResult.NO_SPACE


@pytest.mark.parametrize("fault", ["loss:0.2", "dup:0.5"])
def test_lossy_and_duplicating_links_still_deliver_everything(make_sim, connect, fault):
    sim = make_sim(faults=[fault], seed=11)
    v = Vehicle(connect(sim_url(sim)))
    items = _items(25)
    # Recovering a lost request takes ArduPilot's 1 s re-request: give the retries room for several.
    t = TransferTimeouts(timeout_s=0.5, item_timeout_s=0.25, retries=24)
    up = _wait(v.upload_mission(items, t), 40)
    # The final MISSION_ACK may itself be lost: then every item was still asked for.
    assert up.outcome is TransferResult.ACCEPTED or (up.outcome is TransferResult.TIMEOUT and up.last_item_requested)
    down = _wait(v.download_mission(t), 40)
    assert down.ok and compare_readback(items, down.items, ARDUPILOT) is None
    if fault.startswith("dup"):
        requests = [r for r in read_trace(sim.trace_path) if r.get("type") == "MISSION_REQUEST"
                    and r["dir"] == "out"]
        seqs = [r["fields"]["seq"] for r in requests]
        assert len(seqs) > len(set(seqs))  # duplicates were sent, and served


class SilentAutopilot(PeerAutopilot):
    """Heartbeats only; answers no mission message, or (``answer_requests``) asks for every
    item at once, last first, each twice."""

    def __init__(self, answer_requests=False, legacy=False):
        self.answer, self.legacy = answer_requests, legacy
        super().__init__()

    @property
    def got(self):
        return [m for _, m in self.received]

    def on_message(self, m):
        if self.answer and m.get_type() == "MISSION_COUNT":
            send = self.me.mission_request_send if self.legacy else self.me.mission_request_int_send
            for seq in reversed(range(m.count)):
                for _ in range(2):
                    send(m.get_srcSystem(), m.get_srcComponent(), seq, 0)


def test_retries_then_timeout_against_a_silent_autopilot(connect):
    peer = SilentAutopilot()
    try:
        v = Vehicle(connect(f"udpout:127.0.0.1:{peer.port}"))
        up = _wait(v.upload_mission(_items(3), TransferTimeouts(timeout_s=0.2, item_timeout_s=0.05, retries=3)))
        assert up.outcome is TransferResult.TIMEOUT
        counts = [m for m in peer.got if m.get_type() == "MISSION_COUNT"]
        assert len(counts) == 4  # the first and 3 retries
    finally:
        peer.close()


@pytest.mark.parametrize("legacy, legacy_items", [(False, False), (True, False), (True, True)])
def test_out_of_order_duplicate_and_legacy_requests_are_served(connect, legacy, legacy_items):
    peer = SilentAutopilot(answer_requests=True, legacy=legacy)
    try:
        v = Vehicle(connect(f"udpout:127.0.0.1:{peer.port}"))
        up = v.upload_mission(_items(4), TransferTimeouts(timeout_s=0.3, item_timeout_s=0.3, retries=0,
                                                          legacy_items=legacy_items))
        end = time.monotonic() + 3
        kind = "MISSION_ITEM" if legacy_items else "MISSION_ITEM_INT"
        while time.monotonic() < end and len([m for m in peer.got if m.get_type() == kind]) < 8:
            time.sleep(0.01)
        served = [m.seq for m in peer.got if m.get_type() == kind]
        assert sorted(served) == [0, 0, 1, 1, 2, 2, 3, 3]
        if legacy_items:
            item = next(m for m in peer.got if m.get_type() == "MISSION_ITEM" and m.seq == 1)
            assert item.x == pytest.approx(-30.07001, abs=1e-6)  # float degrees in the legacy message
        _wait(up)
        assert up.outcome is TransferResult.TIMEOUT  # this peer never acks
    finally:
        peer.close()


def test_cancel_tells_the_autopilot(connect):
    peer = SilentAutopilot()
    try:
        v = Vehicle(connect(f"udpout:127.0.0.1:{peer.port}"))
        up = v.upload_mission(_items(3))
        time.sleep(0.1)
        up.cancel()
        assert up.outcome is TransferResult.CANCELLED
        end = time.monotonic() + 2
        while time.monotonic() < end and not [m for m in peer.got if m.get_type() == "MISSION_ACK"]:
            time.sleep(0.01)
        ack = next(m for m in peer.got if m.get_type() == "MISSION_ACK")
        assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED
    finally:
        peer.close()


def test_invalid_sequence_ack_does_not_end_an_upload(make_sim, connect):
    """ArduPilot acks a resent item with INVALID_SEQUENCE and keeps going; so must we."""
    sim = make_sim(faults=["dup:1.0"])  # every request twice: every second item is out of sequence
    v = Vehicle(connect(sim_url(sim)))
    items = _items(15)
    up = _wait(v.upload_mission(items))
    assert up.outcome is TransferResult.ACCEPTED
    assert up.out_of_sequence_acks > 0
    acks = [r["fields"]["type"] for r in read_trace(sim.trace_path)
            if r.get("type") == "MISSION_ACK" and r["dir"] == "out" and not r.get("dropped")]
    assert M.MAV_MISSION_INVALID_SEQUENCE in acks and M.MAV_MISSION_ACCEPTED in acks
    # The last item, asked for twice, went twice: ArduCopter answers the one after its ACCEPTED with ERROR.
    assert acks[-1] in (M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_ERROR)


class ArduCopterLikeUploads(PeerAutopilot):
    """Takes uploads as ArduCopter 4.1 SITL was seen to: a duplicate item gets INVALID_SEQUENCE and the upload
    stays open, the item is asked for again every ``rerequest_s``; an item with no upload open gets
    MISSION_ERROR. ``lose_request`` drops its first request for that seq; ``lose_final_ack`` its ACCEPTED."""

    def __init__(self, rerequest_s=1.0, lose_request=None, lose_final_ack=False):
        self.rerequest_s, self.lose_request, self.lose_final_ack = rerequest_s, lose_request, lose_final_ack
        self.rx = None  # [count, next, last request time]
        self.acks = []
        super().__init__()

    def _ask(self, m_or_peer, seq):
        self.rx[2] = time.monotonic()
        if seq == self.lose_request:
            self.lose_request = None
            return
        self.me.mission_request_send(*self.client, seq, 0)

    def on_message(self, m):
        kind = m.get_type()
        if kind == "MISSION_COUNT":
            self.client = (m.get_srcSystem(), m.get_srcComponent())
            self.rx = [m.count, 0, 0.0]
            self._ask(m, 0)
        elif kind == "MISSION_ITEM_INT":
            if self.rx is None:
                self.acks.append(M.MAV_MISSION_ERROR)
                self.me.mission_ack_send(*self.client, M.MAV_MISSION_ERROR, 0)
            elif m.seq != self.rx[1]:
                self.acks.append(M.MAV_MISSION_INVALID_SEQUENCE)
                self.me.mission_ack_send(*self.client, M.MAV_MISSION_INVALID_SEQUENCE, 0)
            else:
                self.rx[1] += 1
                if self.rx[1] < self.rx[0]:
                    self._ask(m, self.rx[1])
                else:
                    self.rx = None
                    if not self.lose_final_ack:
                        self.me.mission_ack_send(*self.client, M.MAV_MISSION_ACCEPTED, 0)

    def on_heartbeat_time(self):
        super().on_heartbeat_time()
        if self.rx is not None and time.monotonic() - self.rx[2] > self.rerequest_s:
            self._ask(None, self.rx[1])

    heartbeat_period_s = 0.05


def test_a_lost_request_answered_by_invalid_sequence_costs_no_retries(connect):
    # The request for item 3 is lost; the resent item 2 draws INVALID_SEQUENCE every item timeout until the
    # autopilot asks again, after longer than the retries alone would last (5 x 0.25 s).
    peer = ArduCopterLikeUploads(rerequest_s=1.6, lose_request=3)
    try:
        v = Vehicle(connect(peer.url))
        up = _wait(v.upload_mission(_items(6)))
        assert up.outcome is TransferResult.ACCEPTED, up.detail
        assert up.out_of_sequence_acks >= 5
    finally:
        peer.close()


def test_a_silent_autopilot_still_times_out_however_the_retries_are_refunded(connect):
    peer = ArduCopterLikeUploads(rerequest_s=60, lose_request=3)
    try:
        v = Vehicle(connect(peer.url))
        t = TransferTimeouts(timeout_s=0.3, item_timeout_s=0.1, retries=2)
        up = _wait(v.upload_mission(_items(6), t))
        assert up.outcome is TransferResult.TIMEOUT and not up.last_item_requested
        assert up.seconds == pytest.approx(0.3 * 3, abs=0.4)  # stall_s: no progress for that long
    finally:
        peer.close()


def test_a_lost_final_ack_answered_by_mission_error_is_left_to_the_read_back(connect):
    peer = ArduCopterLikeUploads(lose_final_ack=True)
    try:
        v = Vehicle(connect(peer.url))
        up = _wait(v.upload_mission(_items(4)))
        assert up.outcome is TransferResult.TIMEOUT and up.last_item_requested
        assert "final MISSION_ACK was lost" in up.detail and peer.acks == [M.MAV_MISSION_ERROR]
        assert up.seconds < 2.5  # one resend of the last item, not five
    finally:
        peer.close()
