"""The link's faults on PX4's UDP link (executive.sitl.faults.UdpFaultRelay), against a stand-in for PX4's API
link on loopback: what passes both ways, an outage timed by the autopilot's own time_boot_ms, loss, and garbage
that the executive's parser throws away. (Flown on PX4 SITL in a fleet: tests/sitl/test_fleet_px4_link.py.)"""

from __future__ import annotations

import socket
import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.sim.faults import parse_fault
from executive.sitl.faults import AutopilotTime, UdpFaultRelay

pytestmark = pytest.mark.timeout(30)


class Px4Stand:
    """A UDP port as PX4's API link is: it answers whoever sent to it last."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.mav = mavutil.mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.peer: tuple[str, int] | None = None
        self.heard: list[str] = []

    def send_time(self, boot_ms: int) -> None:
        assert self.peer is not None
        self.sock.sendto(self.mav.system_time_encode(0, boot_ms).pack(self.mav), self.peer)

    def take(self) -> None:
        parser = mavutil.mavlink.MAVLink(None)
        while True:
            try:
                data, self.peer = self.sock.recvfrom(65536)
            except TimeoutError:
                return
            self.heard += [m.get_type() for m in parser.parse_buffer(data) or ()]


def times_heard(conn, quiet_s: float = 1.5) -> list[int]:
    """SYSTEM_TIME's time_boot_ms as the executive hears them, until nothing comes for ``quiet_s``."""
    out = []
    while (m := conn.recv_match(type="SYSTEM_TIME", blocking=True, timeout=quiet_s)) is not None:
        out.append(m.time_boot_ms)
    return out


def flown(faults: list[str], boot_ms: list[int], seed: int = 1) -> tuple[list[int], UdpFaultRelay, Px4Stand]:
    px4 = Px4Stand()
    relay = UdpFaultRelay(px4.port, AutopilotTime(1.0), [parse_fault(f) for f in faults], seed)
    conn = mavutil.mavlink_connection(relay.url, source_system=255, source_component=190)
    try:
        conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        deadline = time.monotonic() + 5
        while px4.peer is None and time.monotonic() < deadline:
            px4.take()
        assert px4.heard == ["HEARTBEAT"]  # the executive's, through the relay to PX4's port
        got = []
        for k, ms in enumerate(boot_ms):
            px4.send_time(ms)
            if k % 50 == 49:  # within a socket's receive buffer (about 270 small datagrams)
                got += times_heard(conn, 0.05)
        return got + times_heard(conn), relay, px4
    finally:
        conn.close()
        relay.close()
        px4.sock.close()


def test_without_faults_everything_passes_both_ways():
    got, relay, _ = flown([], list(range(1000, 1100)))
    assert got == list(range(1000, 1100))
    assert relay.counts == {"dropped": 0, "outage_dropped": 0, "noise_bursts": 0, "corrupted": 0}


def test_an_outage_starts_at_the_autopilots_own_time():
    # Due at 5 s of PX4's time: what PX4 sent before passes; from the first message at 5 s on, 30 s of silence.
    got, relay, _ = flown(["outage:30@5"], [4000, 4500, 4900, 5000, 5100, 5200])
    assert got == [4000, 4500, 4900]
    assert relay.events == [{"autopilot_s": 5.0, "event": "outage", "seconds": 30.0}]
    assert relay.counts["outage_dropped"] == 3


def test_loss_drops_each_message_with_its_chance():
    sent = list(range(2000, 2400))
    got, relay, _ = flown(["loss:0.2"], sent, seed=3)
    assert set(got) <= set(sent) and got == sorted(got)  # nothing made up, nothing out of order
    assert len(sent) - len(got) == relay.counts["dropped"]  # the executive's heartbeat went through
    assert 40 < relay.counts["dropped"] < 120


def test_garbage_before_or_in_a_message_is_thrown_away_by_the_executives_parser():
    sent = list(range(2000, 2400))
    got, relay, _ = flown(["garbage:0.1"], sent, seed=3)
    assert set(got) <= set(sent) and got == sorted(got)  # no message made of noise, nothing out of order
    assert relay.counts["noise_bursts"] > 5 and relay.counts["corrupted"] > 5, relay.counts
    # a flipped bit fails the CRC; noise may swallow the message after it too, as on a serial line
    assert relay.counts["corrupted"] <= len(sent) - len(got) < len(sent) / 2
