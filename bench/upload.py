"""Mission upload, three clients on each peer, alternated run by run.

Contenders: the executive's upload engine (``Vehicle.upload_mission``), MAVSDK's ``MissionRaw.upload_mission``
(an independent C++ implementation), and a plain pymavlink request/answer loop. Peers: MAVSDK's
``MissionRawServer`` in the autopilot role (UDP loopback), the built-in simulator (a separate process, UDP),
ArduCopter SITL (``../shared/ardupilot-sitl``, speed-up 1, TCP: each client on its own SERIAL port) when
present, and any ``--peer URL``. Seconds from MISSION_COUNT to the final MISSION_ACK as each client sees it.
"""

from __future__ import annotations

import socket
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Callable

from bench.common import Figure, alternate, save, table

ROOT = Path(__file__).resolve().parent.parent
SITL_DIR = ROOT.parent / "shared" / "ardupilot-sitl"
LAT, LON = -300720000, -511200000


def items(n: int) -> list[tuple[int, int, float, int, int, float]]:
    """(command, frame, hold, x, y, z): a home placeholder, a take-off, waypoints, RTL."""
    out = [(16, 0, 0.0, LAT, LON, 0.0), (22, 3, 0.0, 0, 0, 15.0)]
    out += [(16, 3, 0.0, LAT - 40 * (i % 50), LON + 30 * (i // 50), 15.0) for i in range(max(0, n - 3))]
    return (out + [(20, 0, 0.0, 0, 0, 0.0)])[:n]


# -- contenders: each is set up once per peer and returns a callable that uploads and times it ------------------
def executive(url: str, plan: list[Any]) -> tuple[Callable[[], float], Callable[[], None]]:
    from executive.link import LinkConfig, MavlinkLink
    from executive.mission_items import MissionItem
    from executive.vehicle import Vehicle
    link = MavlinkLink(LinkConfig(url=url, streams=False))
    link.open()
    if not link.wait_autopilot(15):
        link.close()
        raise RuntimeError(f"no autopilot on {url}")
    vehicle = Vehicle(link)
    mission = [MissionItem(c, f, h, 0, 0, 0, x, y, z) for c, f, h, x, y, z in plan]
    done = threading.Event()
    link.on_protocol_event = done.set  # the reader thread says when the transfer ends: no polling for the GIL

    def once() -> float:
        done.clear()
        t0 = time.perf_counter()
        up = vehicle.upload_mission(mission)
        while not up.finished:
            done.wait(0.05)
            done.clear()
        if not up.ok:
            raise RuntimeError(f"upload {up.outcome}")
        return time.perf_counter() - t0
    return once, link.close


def plain(url: str, plan: list[Any]) -> tuple[Callable[[], float], Callable[[], None]]:
    from pymavlink import mavutil
    conn = mavutil.mavlink_connection(url, source_system=255, source_component=190, dialect="ardupilotmega")
    conn.WIRE_PROTOCOL_VERSION = conn.mav.WIRE_PROTOCOL_VERSION = "2.0"
    hb, end = None, time.monotonic() + 15
    while hb is None and time.monotonic() < end:  # a UDP autopilot answers once it has heard us
        conn.mav.heartbeat_send(6, 8, 0, 0, 4)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcComponent() != 1:
            hb = None
    if hb is None:
        raise RuntimeError(f"no heartbeat on {url}")
    ts, tc = hb.get_srcSystem(), hb.get_srcComponent()

    def once() -> float:
        t0 = time.perf_counter()
        conn.mav.mission_count_send(ts, tc, len(plan), 0)
        while True:
            m = conn.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True,
                                timeout=3)
            if m is None:
                raise RuntimeError("no answer within 3 s")
            if m.get_type() == "MISSION_ACK":
                if m.type == 13:  # INVALID_SEQUENCE: ArduPilot's answer to a resent item, the upload goes on
                    continue
                if m.type != 0:
                    raise RuntimeError(f"MISSION_ACK {m.type}")
                return time.perf_counter() - t0
            c, f, h, x, y, z = plan[m.seq]
            conn.mav.mission_item_int_send(ts, tc, m.seq, f, c, 0, 1, h, 0, 0, 0, x, y, z, 0)
    return once, conn.close


def mavsdk_client(url: str, plan: list[Any]) -> tuple[Callable[[], float], Callable[[], None]]:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    m.add_any_connection(_mavsdk_url(url))
    system = m.first_autopilot(15.0)
    if system is None:
        m.destroy()
        raise RuntimeError(f"MAVSDK found no autopilot on {url}")
    mission = MissionRaw(system)
    mission_items = [MissionItem(i, f, c, int(i == 0), 1, h, 0, 0, 0, x, y, z, 0)
                     for i, (c, f, h, x, y, z) in enumerate(plan)]

    def once() -> float:
        t0 = time.perf_counter()
        mission.upload_mission(mission_items)
        return time.perf_counter() - t0
    return once, m.destroy


def _mavsdk_url(url: str) -> str:
    kind, host, port = url.split(":")
    return {"udpout": f"udpout://{host}:{port}", "udpin": f"udpin://{host}:{port}",
            "tcp": f"tcpout://{host}:{port}"}.get(kind, url)


CONTENDERS = {"bt-exec": executive, "MAVSDK MissionRaw": mavsdk_client, "pymavlink loop": plain}


# -- peers: each yields the URL every contender connects to (SITL: one SERIAL port each) --------------------------
def _free_udp() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def mavsdk_server() -> tuple[dict[str, str], Callable[[], None]]:
    """One MissionRawServer per client: a UDP listener answers every peer it has heard, so clients must not share."""
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw_server import MissionRawServer
    urls, servers = {}, []
    for name in CONTENDERS:
        port = _free_udp()
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.AUTOPILOT))
        m.add_any_connection(f"udpin://127.0.0.1:{port}")
        server = MissionRawServer(m.server_component())
        server.subscribe_incoming_mission(lambda *_: None)
        servers.append((m, server))
        urls[name] = f"udpout:127.0.0.1:{port}"
    return urls, lambda: [m.destroy() for m, _ in servers]


def simulator() -> tuple[dict[str, str], Callable[[], None]]:
    from executive.sim.process import SimProcess
    sims = {c: SimProcess(["--gps-delay", "0", "--prearm", "0"]) for c in CONTENDERS}
    time.sleep(0.5)  # past the boot calibration, when ArduCopter ignores the mission protocol
    return {c: s.url for c, s in sims.items()}, lambda: [s.stop() for s in sims.values()]


def arducopter() -> tuple[dict[str, str], Callable[[], None]]:
    import sys
    sys.path.insert(0, str(ROOT))
    from tests.sitl.conftest import Sitl
    sitl = Sitl(Path(tempfile.mkdtemp(prefix="bench-sitl-")), speedup=1)
    time.sleep(2.0)
    ports = {"bt-exec": sitl.base, "pymavlink loop": sitl.base + 2, "MAVSDK MissionRaw": sitl.base + 3}
    return {c: f"tcp:127.0.0.1:{p}" for c, p in ports.items()}, sitl.stop


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    sizes = [10] if quick else [10, 100, 500]
    chosen: dict[str, Callable[[], tuple[dict[str, str], Callable[[], None]]]] = {
        "MAVSDK MissionRawServer (UDP)": mavsdk_server, "simulator (UDP)": simulator}
    notes = []
    if (SITL_DIR / "arducopter").exists() and not quick:
        chosen["ArduCopter SITL 4.1 (TCP, speed-up 1)"] = arducopter
    elif not quick:
        notes.append(f"ArduCopter SITL left out: {SITL_DIR} is absent")
    for url in peers or []:
        chosen[url] = lambda url=url: ({c: url for c in CONTENDERS}, lambda: None)  # type: ignore[misc]
    figures: list[Figure] = []
    rows = []
    for peer_name, start in chosen.items():
        urls, stop = start()
        try:
            for n in sizes:
                plan = items(n)
                made, closers = {}, []
                for name, make in CONTENDERS.items():
                    try:
                        once, close = make(urls[name], plan)
                        made[name] = once
                        closers.append(close)
                    except Exception as exc:
                        failed = Figure("upload", f"{peer_name}, {n} items", name,
                                        error=f"{type(exc).__name__}: {exc}"[:160])
                        figures.append(failed)
                        rows.append(failed.row())
                try:
                    for f in made.values():  # one untimed upload each: connections warm, missions equal
                        f()
                    got = alternate(made, runs, "upload", f"{peer_name}, {n} items")
                finally:
                    for close in closers:
                        close()
                figures += got
                ref = next((g for g in got if g.contender == "MAVSDK MissionRaw"), None)
                rows += [g.row(1000, " ms", ref) for g in got]
        finally:
            stop()
    save("upload", figures, notes)
    header = ["peer, size", "client", "median", "min", "max", "÷ MAVSDK"]
    return table(f"Mission upload, median of {runs} alternated runs (ms)", header, rows) + (
        "\n  " + "\n  ".join(notes) if notes else "")
