"""The SITL tests' relays are the campaign's (executive.sitl.faults) with a tap: what the executive sent is kept
(also while stalled), a stall drops both ways, a subclass may drop more, and the TCP relay hangs up on the
autopilot's side when the executive goes (ArduCopter's SERIAL port takes one client at a time)."""

from __future__ import annotations

import socket
import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.sitl.faults import AutopilotTime, FaultRelay, UdpFaultRelay
from tests.executive.campaign.test_udp_fault_relay import Px4Stand

pytestmark = pytest.mark.timeout(30)
M = mavutil.mavlink


def _heartbeat(mav) -> bytes:
    return mav.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(mav)


def _until(done, timeout_s: float = 5.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        time.sleep(0.01)


class TcpStand:
    """A TCP port as ArduCopter's SERIAL0 is: one client, what it sent, and whether it hung up."""

    def __init__(self) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.client: socket.socket | None = None
        self.heard: list[str] = []
        self.hung_up = False
        self._parser = M.MAVLink(None)
        self._parser.robust_parsing = True

    def take(self) -> None:
        if self.client is None:
            self.server.settimeout(0.05)
            try:
                self.client, _ = self.server.accept()
            except TimeoutError:
                return
            self.client.settimeout(0.05)
        try:
            data = self.client.recv(65536)
        except TimeoutError:
            return
        if not data:
            self.hung_up = True
        self.heard += [m.get_type() for m in self._parser.parse_buffer(data) or () if m.get_type() != "BAD_DATA"]

    def close(self) -> None:
        for s in (self.client, self.server):
            if s is not None:
                s.close()


def test_the_tcp_relay_taps_what_the_executive_sends_and_hangs_up_upstream_when_it_goes():
    stand = TcpStand()
    relay = FaultRelay(stand.port, AutopilotTime(1.0), [], 0, tap=True)
    executive = socket.create_connection(("127.0.0.1", relay.port))
    mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
    try:
        executive.sendall(_heartbeat(mav) + b"\x00\x01noise" + _heartbeat(mav))
        _until(lambda: (stand.take(), len(stand.heard) == 2)[1])
        assert stand.heard == ["HEARTBEAT", "HEARTBEAT"]
        assert [m.get_type() for m in relay.messages()] == ["HEARTBEAT", "HEARTBEAT"]  # not the noise
        executive.close()
        _until(lambda: (stand.take(), stand.hung_up)[1])
        assert stand.hung_up
    finally:
        executive.close()
        relay.close()
        stand.close()


def test_a_stall_drops_both_ways_and_the_tap_keeps_what_the_executive_tried():
    px4 = Px4Stand()
    relay = UdpFaultRelay(px4.port, AutopilotTime(1.0), [], 0, tap=True)
    conn = mavutil.mavlink_connection(relay.url, source_system=255, source_component=190)
    try:
        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        _until(lambda: (px4.take(), px4.peer is not None)[1])
        px4.send_time(1000)
        assert conn.recv_match(type="SYSTEM_TIME", blocking=True, timeout=5).time_boot_ms == 1000
        relay.stall(600.0)
        conn.mav.ping_send(0, 0, 0, 0)
        px4.send_time(2000)
        assert conn.recv_match(type="SYSTEM_TIME", blocking=True, timeout=0.5) is None
        px4.take()
        assert px4.heard == ["HEARTBEAT"]
        _until(lambda: len(relay.messages()) == 2)
        assert [m.get_type() for m in relay.messages()] == ["HEARTBEAT", "PING"]
        assert [m.get_type() for m in relay.messages(delivered_only=True)] == ["HEARTBEAT"]
        assert relay.messages(kinds=("PING",))[0].get_type() == "PING"
    finally:
        conn.close()
        relay.close()
        px4.sock.close()


class NoPings(UdpFaultRelay):
    def _drops(self, msg, from_autopilot: bool) -> bool:
        return msg.get_type() == "PING"


def test_a_subclass_drops_what_it_says_and_the_rest_goes_on():
    px4 = Px4Stand()
    relay = NoPings(px4.port, AutopilotTime(1.0), [], 0, tap=True)
    conn = mavutil.mavlink_connection(relay.url, source_system=255, source_component=190)
    try:
        conn.mav.ping_send(0, 0, 0, 0)
        conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        _until(lambda: (px4.take(), px4.heard == ["HEARTBEAT"])[1])
        assert px4.heard == ["HEARTBEAT"]
        assert [m.get_type() for m in relay.messages(delivered_only=True)] == ["HEARTBEAT"]
    finally:
        conn.close()
        relay.close()
        px4.sock.close()
