"""How many autopilot messages per second the link's reader path folds into telemetry.

A real ArduCopter asked for every stream sends over 400 messages/s; this
measures the link's per-message work (pymavlink parse + target filter +
TelemetryStore.update + protocol handlers) on this machine, without sockets.

    python bench/parse_rate.py [N]
"""

import sys
import time

from pymavlink.dialects.v20 import ardupilotmega as M

import executive  # noqa: F401
from executive.link import LinkConfig, MavlinkLink


def traffic(n: int) -> bytes:
    ap = M.MAVLink(None, srcSystem=1, srcComponent=1)
    mix = [
        ap.heartbeat_encode(2, 3, 0x59, 3, 4),
        ap.sys_status_encode(0, 0, 0, 300, 12100, 1600, 80, 0, 0, 0, 0, 0, 0),
        ap.global_position_int_encode(1000, -300720000, -511200000, 110000, 40000, 100, 0, 0, 9000),
        ap.gps_raw_int_encode(0, 3, -300720000, -511200000, 110000, 90, 120, 1000, 0, 12),
        ap.attitude_encode(1000, 0.01, 0.02, 1.5, 0, 0, 0),
        ap.vfr_hud_encode(10, 10, 90, 50, 110, 0),
        ap.mission_current_encode(3, 13),
        ap.battery_status_encode(0, 0, 1, 32767, [4100] * 3 + [65535] * 7, 1600, 1200, -1, 80),
    ]
    out = bytearray()
    for i in range(n):
        out += mix[i % len(mix)].pack(ap)
    return bytes(out)


def main(n: int = 100_000) -> None:
    data = traffic(n)
    link = MavlinkLink(LinkConfig(url="udpout:127.0.0.1:9"))
    link.target_system, link.target_component, link.flavour = 1, 1, "ardupilot"
    link.discovered.set()
    parser = M.MAVLink(None)
    t0 = time.perf_counter()
    msgs = parser.parse_buffer(data)
    t1 = time.perf_counter()
    for msg in msgs:
        link._dispatch(msg, t1)
    t2 = time.perf_counter()
    rate = n / (t2 - t0)
    print(f"{n} messages: parse {n / (t1 - t0):,.0f}/s, parse+fold {rate:,.0f}/s "
          f"({1e6 / rate:.1f} us each; {rate / 400:,.0f}x a full ArduCopter stream of 400/s)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 100_000)
