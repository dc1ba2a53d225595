"""Upload and read-back time of 10 and 500 items against the simulator over UDP loopback.

    python bench/upload.py
"""

import statistics
import time

import executive  # noqa: F401
from executive.link import LinkConfig, MavlinkLink
from executive.mission_items import MissionItem, home_placeholder
from executive.sim.autopilot import SimAutopilot
from executive.sim.transport import UdpTransport
from executive.sim.vehicle_model import Config
from executive.vehicle import Vehicle


def _wait(t):
    while not t.finished:
        time.sleep(0.001)
    assert t.ok, t.outcome
    return t.seconds


def main() -> None:
    sim = SimAutopilot(UdpTransport("127.0.0.1", 0), Config(gps_delay_s=0, prearm_s=0, boot_s=0)).start()
    link = MavlinkLink(LinkConfig(url=f"udpout:127.0.0.1:{sim.transport.address[1]}"))
    link.open()
    assert link.wait_autopilot(5)
    v = Vehicle(link)
    try:
        for n in (10, 500):
            items = [home_placeholder()] + [MissionItem.at(16, -30.07 - i * 1e-5, -51.12, 40) for i in range(n - 1)]
            ups, downs = [], []
            for _ in range(5):
                ups.append(_wait(v.upload_mission(items)))
                downs.append(_wait(v.download_mission()))
            print(f"{n} items: upload {statistics.median(ups) * 1000:.0f} ms, "
                  f"read-back {statistics.median(downs) * 1000:.0f} ms (median of 5)")
    finally:
        link.close()
        sim.stop()


if __name__ == "__main__":
    main()
