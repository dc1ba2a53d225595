"""How many autopilot messages per second the link's reader path folds into telemetry.

A real ArduCopter asked for every stream sends over 400 messages/s; this
measures the link's per-message work (pymavlink parse + target filter +
TelemetryStore.update + protocol handlers) on this machine, without sockets.

    .venv/bin/python -m bench parse
"""

import time

from pymavlink.dialects.v20 import ardupilotmega as M

from bench.common import alternate, save
from executive.mavlink.link import MavlinkLink
from executive.mavlink.link_config import LinkConfig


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


def _once(data: bytes, n: int) -> float:
    link = MavlinkLink(LinkConfig(url="udpout:127.0.0.1:9"))
    link.target_system, link.target_component, link.mav_autopilot = 1, 1, M.MAV_AUTOPILOT_ARDUPILOTMEGA
    link.discovered.set()
    parser = M.MAVLink(None)
    t0 = time.perf_counter()
    for msg in parser.parse_buffer(data):
        link._dispatch(msg, t0)
    return (time.perf_counter() - t0) / n  # seconds per message


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    n = 2_000 if quick else 100_000
    data = traffic(n)
    figures = alternate({"parse + fold": lambda: _once(data, n)}, runs, "parse", f"{n} messages")
    save("parse", figures)
    f = figures[0]
    if f.error or f.median is None:
        return f"parse: failed: {f.error}"
    rate = 1 / f.median
    return (f"Reader path (pymavlink parse + target filter + telemetry fold), median of {runs}: "
            f"{rate:,.0f} messages/s ({f.median * 1e6:.1f} µs each; {rate / 400:,.0f}× a full ArduCopter "
            f"stream of 400/s)")
