"""The PTY transport, opened by the executive through pyserial at a set baud rate."""

import time

import serial

from executive.autopilots.ardupilot import STORAGE as ARDUPILOT
from executive.autopilots.storage import compare_readback
from executive.mavlink.mission_items import MissionItem, home_placeholder
from executive.sim.autopilot import SimAutopilot
from executive.sim.transport import PtyTransport
from executive.sim.vehicle_model import Config
from executive.vehicle.mavlink_vehicle import Vehicle


def test_executive_over_a_pty_at_921600(connect):
    transport = PtyTransport()
    sim = SimAutopilot(transport, Config(gps_delay_s=0, prearm_s=0, boot_s=0)).start()
    try:
        link = connect(transport.device, baud=921600)
        port = link._conn.port
        assert isinstance(port, serial.Serial) and port.baudrate == 921600
        items = [home_placeholder()] + [MissionItem.at(16, -30.07 - i * 1e-4, -51.12, 30) for i in range(20)]
        v = Vehicle(link)
        up = v.upload_mission(items)
        end = time.monotonic() + 10
        while not up.finished and time.monotonic() < end:
            time.sleep(0.01)
        assert up.ok
        down = v.download_mission()
        while not down.finished and time.monotonic() < end:
            time.sleep(0.01)
        assert down.ok and compare_readback(items, down.items, ARDUPILOT) is None
    finally:
        sim.stop()


def test_a_baud_limited_pty_carries_bytes_no_faster_than_the_line():
    import os
    transport = PtyTransport(baud=9600)  # 960 bytes a second each way
    client = os.open(transport.device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    try:
        sent = bytes(range(256)) * 2  # 512 bytes: 0.53 s on the line
        t0 = time.monotonic()
        transport._write(sent)
        got = bytearray()
        while len(got) < len(sent) and time.monotonic() < t0 + 5:
            transport._read(0.005)
            try:
                got += os.read(client, 4096)
            except BlockingIOError:
                pass
        assert bytes(got) == sent and time.monotonic() - t0 >= 0.5
        # The other way: what the client writes reaches the simulator once it has crossed the line.
        os.write(client, sent)
        t0, got = time.monotonic(), bytearray()
        while len(got) < len(sent) and time.monotonic() < t0 + 5:
            got += transport._read(0.01)
        assert bytes(got) == sent and time.monotonic() - t0 >= 0.5
    finally:
        os.close(client)
        transport.close()
