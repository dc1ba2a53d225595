"""The PTY transport, opened by the executive through pyserial at a set baud rate."""

import time

import serial

from executive.mission_items import MissionItem, home_placeholder
from executive.mission_storage import ARDUPILOT, compare_readback
from executive.sim.autopilot import SimAutopilot
from executive.sim.transport import PtyTransport
from executive.sim.vehicle_model import Config
from executive.vehicle import Vehicle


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
