"""The executive's mission client against two autopilot sides: the simulator and MAVSDK's MissionRawServer.

The state machines' edge cases (lost requests, INVALID_SEQUENCE, a lost final ack, cancelling) are in
test_mission_protocol.py, on a scripted clock."""

import socket
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.autopilots.ardupilot import STORAGE as ARDUPILOT
from executive.autopilots.storage import STRICT, compare_readback
from executive.mavlink.mission_items import MissionItem, home_placeholder
from executive.mavlink.mission_transfer import TransferResult, TransferTimeouts
from executive.vehicle.mavlink_vehicle import Vehicle
from tests.conftest import read_trace, sim_url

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
    assert not v.flavour.storage.home_slot  # MAVSDK's server is not ArduPilot: no home slot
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
