"""Mission upload, three clients on each peer, alternated run by run.

Contenders: the executive's upload engine (``Vehicle.upload_mission``), MAVSDK's ``MissionRaw.upload_mission``
(an independent C++ implementation), and a plain pymavlink request/answer loop. Peers: MAVSDK's
``MissionRawServer`` in the autopilot role (UDP loopback), the built-in simulator (a separate process, UDP),
ArduCopter SITL (``../shared/ardupilot-sitl``, speed-up 1, TCP: each client on its own SERIAL port) when
present, the simulator on a pty carried at 57600 baud (a telemetry radio), and any ``--peer URL``. Seconds from
MISSION_COUNT to the final MISSION_ACK as each client sees it.

After the timed runs, each client uploads once more through a wire tap in its own process (``bench/tap.py``):
the median time from a MISSION_REQUEST leaving the tap to the client's MISSION_ITEM_INT reaching it. On the
57600-baud line the time is also given against its physical floor: every byte of the transfer (COUNT, each
request and item, the ACK) at 10 bits a byte.
"""

from __future__ import annotations

import socket
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench.common import RESULTS, Figure, alternate, save, table

ROOT = Path(__file__).resolve().parent.parent
SITL_DIR = ROOT.parent / "shared" / "ardupilot-sitl"
LAT, LON = -300720000, -511200000
MAVSDK_LOG = RESULTS.with_name("upload-mavsdk.log")


def _mavsdk_log_to_file() -> None:
    """MAVSDK's C++ core logs every connection and component at debug level to stderr; keep it in a file, beside
    the records' folder, so that the benchmark's own output is its table."""
    from mavsdk.logging import log_subscribe
    log = MAVSDK_LOG.open("w", encoding="utf-8")

    def to_file(level: Any, message: str, file: str | None, line: int) -> bool:
        log.write(f"{level.name} {message} ({file}:{line})\n")
        log.flush()
        return True  # MAVSDK's own logging to stderr is left out

    log_subscribe(to_file)


def items(n: int) -> list[tuple[int, int, float, int, int, float]]:
    """(command, frame, hold, x, y, z): a home placeholder, a take-off, waypoints, RTL."""
    out = [(16, 0, 0.0, LAT, LON, 0.0), (22, 3, 0.0, 0, 0, 15.0)]
    out += [(16, 3, 0.0, LAT - 40 * (i % 50), LON + 30 * (i // 50), 15.0) for i in range(max(0, n - 3))]
    return (out + [(20, 0, 0.0, 0, 0, 0.0)])[:n]


# -- contenders: each is set up once per peer and returns a callable that uploads and times it ------------------
SERIAL_BAUD = 57600


def executive(url: str, plan: list[Any], baud: int = 115200) -> tuple[Callable[[], float], Callable[[], None]]:
    from executive.mavlink.link import MavlinkLink
    from executive.mavlink.link_config import LinkConfig
    from executive.mavlink.mission_items import MissionItem
    from executive.vehicle.mavlink_vehicle import Vehicle
    link = MavlinkLink(LinkConfig(url=url, baud=baud, streams=False))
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


def plain(url: str, plan: list[Any], baud: int = 115200) -> tuple[Callable[[], float], Callable[[], None]]:
    from executive.mavlink.mavutil_v2 import mavutil
    conn = mavutil.mavlink_connection(url, baud=baud, source_system=255, source_component=190,
                                      dialect="ardupilotmega")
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
        last = conn.mav.mission_count_encode(ts, tc, len(plan), 0)
        conn.mav.send(last)
        silent = 0
        while True:
            m = conn.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True,
                                timeout=3)
            if m is None:  # a datagram lost (a loaded machine): sent again, as any ground station's loop does
                silent += 1
                if silent == 3:
                    raise RuntimeError("no answer within 3 s, three times")
                conn.mav.send(last)
                continue
            if m.get_type() == "MISSION_ACK":
                if m.type == 13:  # INVALID_SEQUENCE: ArduPilot's answer to a resent item, the upload goes on
                    continue
                if m.type != 0:
                    raise RuntimeError(f"MISSION_ACK {m.type}")
                return time.perf_counter() - t0
            c, f, h, x, y, z = plan[m.seq]
            last = conn.mav.mission_item_int_encode(ts, tc, m.seq, f, c, 0, 1, h, 0, 0, 0, x, y, z, 0)
            conn.mav.send(last)
    return once, conn.close


def mavsdk_client(url: str, plan: list[Any], baud: int = 115200) -> tuple[Callable[[], float], Callable[[], None]]:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    m.add_any_connection(f"serial://{url}:{baud}" if url.startswith("/dev/") else _mavsdk_url(url))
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


# -- peers: each gives the URL every contender connects to (SITL: one SERIAL port each) ---------------------------
@dataclass
class Peer:
    urls: dict[str, str]  # contender -> where it connects
    stop: Callable[[], None]
    baud: int = 115200
    # contender -> ("tcp" | "udp", (host, port)) the wire tap forwards to; none: no latency measured
    tap_to: dict[str, tuple[str, tuple[str, int]]] = field(default_factory=dict)
    floor: Callable[[list[Any]], float] | None = None  # the physical floor of an upload, in seconds


def _free_udp() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _udp_target(url: str) -> tuple[str, tuple[str, int]]:
    _, host, port = url.split(":")
    return "udp", (host, int(port))


def mavsdk_server() -> Peer:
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
    return Peer(urls, lambda: [m.destroy() for m, _ in servers], tap_to={c: _udp_target(u) for c, u in urls.items()})


def simulator() -> Peer:
    from executive.sim.process import SimProcess
    sims = {c: SimProcess(["--gps-delay", "0", "--prearm", "0"]) for c in CONTENDERS}
    time.sleep(0.5)  # past the boot calibration, when ArduCopter ignores the mission protocol
    urls = {c: s.url for c, s in sims.items()}
    return Peer(urls, lambda: [s.stop() for s in sims.values()], tap_to={c: _udp_target(u) for c, u in urls.items()})


def serial_line() -> Peer:
    """The simulator on a pty carried at 57600 baud (a SiK telemetry radio's default), one per client."""
    from executive.sim.process import SimProcess
    sims = {c: SimProcess(["--pty", "--pty-baud", str(SERIAL_BAUD), "--gps-delay", "0", "--prearm", "0"])
            for c in CONTENDERS}
    time.sleep(0.5)
    return Peer({c: s.url for c, s in sims.items()}, lambda: [s.stop() for s in sims.values()], baud=SERIAL_BAUD,
                floor=lambda plan: wire_bytes(plan) * 10 / SERIAL_BAUD)


def wire_bytes(plan: list[Any]) -> int:
    """Every byte of an upload on the wire, as MAVLink 2 frames: MISSION_COUNT, then a MISSION_REQUEST (the
    simulator asks as ArduPilot does) and a MISSION_ITEM_INT per item, then the MISSION_ACK."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink
    gcs, ap = mavlink.MAVLink(None, 255, 190), mavlink.MAVLink(None, 1, 1)
    total = len(gcs.mission_count_encode(1, 1, len(plan), 0).pack(gcs))
    for seq, (c, f, h, x, y, z) in enumerate(plan):
        total += len(ap.mission_request_encode(255, 190, seq, 0).pack(ap))
        total += len(gcs.mission_item_int_encode(1, 1, seq, f, c, 0, 1, h, 0, 0, 0, x, y, z, 0).pack(gcs))
    return total + len(ap.mission_ack_encode(255, 190, 0, 0).pack(ap))


def arducopter() -> Peer:
    import sys
    sys.path.insert(0, str(ROOT))
    from tests.sitl.conftest import Sitl
    sitl = Sitl(Path(tempfile.mkdtemp(prefix="bench-sitl-")), speedup=1)
    time.sleep(2.0)
    ports = {"bt-exec": sitl.base, "pymavlink loop": sitl.base + 2, "MAVSDK MissionRaw": sitl.base + 3}
    return Peer({c: f"tcp:127.0.0.1:{p}" for c, p in ports.items()}, sitl.stop,
                tap_to={c: ("tcp", ("127.0.0.1", p)) for c, p in ports.items()})


def _on_the_wire(peer: Peer, name: str, plan: list[Any]) -> float | None:
    """Median seconds from a MISSION_REQUEST to the client's item, seen by a tap between them (one upload)."""
    from bench.tap import Tap
    if name not in peer.tap_to:
        return None
    kind, target = peer.tap_to[name]
    tap = Tap(kind, target)
    try:
        once, close = CONTENDERS[name](tap.url, plan, peer.baud)
        try:
            once()
            tap.latencies()  # the warm-up's
            once()
            got = tap.latencies()
        finally:
            close()
    finally:
        tap.stop()
    return statistics.median(got) if got else None


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    sizes = [10] if quick else [10, 100, 500]
    _mavsdk_log_to_file()
    chosen: dict[str, Callable[[], Peer]] = {
        "MAVSDK MissionRawServer (UDP)": mavsdk_server, "simulator (UDP)": simulator}
    notes = []
    if (SITL_DIR / "arducopter").exists() and not quick:
        chosen["ArduCopter SITL 4.1 (TCP, speed-up 1)"] = arducopter
    elif not quick:
        notes.append(f"ArduCopter SITL left out: {SITL_DIR} is absent")
    chosen[f"simulator, pty at {SERIAL_BAUD} baud"] = serial_line
    for url in peers or []:
        chosen[url] = lambda url=url: Peer(dict.fromkeys(CONTENDERS, url), lambda: None)  # type: ignore[misc]
    figures: list[Figure] = []
    rows = []
    for peer_name, start in chosen.items():
        peer = start()
        try:
            for n in sizes:
                plan = items(n)
                case = f"{peer_name}, {n} items"
                made, closers = {}, []
                for name, make in CONTENDERS.items():
                    try:
                        once, close = make(peer.urls[name], plan, peer.baud)
                        made[name] = once
                        closers.append(close)
                    except Exception as exc:
                        failed = Figure("upload", case, name, error=f"{type(exc).__name__}: {exc}"[:160])
                        figures.append(failed)
                        rows.append(failed.row() + [""])
                try:
                    for name, f in list(made.items()):  # one untimed upload each: connections warm, missions equal
                        try:
                            f()
                        except Exception as exc:  # this contender's failure, said in its row; the others run
                            del made[name]
                            failed = Figure("upload", case, name, error=f"{type(exc).__name__}: {exc}"[:160])
                            figures.append(failed)
                            rows.append(failed.row() + [""])
                    got = alternate(made, runs, "upload", case)
                finally:
                    for close in closers:
                        close()
                floor = peer.floor(plan) if peer.floor else None
                for g in got:
                    if g.error:
                        continue
                    try:
                        wire = _on_the_wire(peer, g.contender, plan)
                    except Exception as exc:  # the latency is extra; a failure to tap is said, not fatal
                        wire = None
                        notes.append(f"{case}, {g.contender}: no tapped upload ({type(exc).__name__}: {exc})")
                    if wire is not None:
                        g.extra["request_to_item_us"] = round(wire * 1e6)
                    if floor:
                        g.extra["floor_s"] = round(floor, 4)
                figures += got
                ref = next((g for g in got if g.contender == "MAVSDK MissionRaw"), None)
                for g in got:
                    extra = []
                    if "request_to_item_us" in g.extra:
                        extra.append(f"{g.extra['request_to_item_us']} µs")
                    if floor and g.median:
                        extra.append(f"{g.median / floor:.2f}× floor ({floor * 1000:.0f} ms)")
                    rows.append(g.row(1000, " ms", ref) + ["; ".join(extra)])
        finally:
            peer.stop()
    save("upload", figures, notes)
    header = ["peer, size", "client", "median", "min", "max", "÷ MAVSDK", "request→item on the wire; floor"]
    return table(f"Mission upload, median of {runs} alternated runs (ms)", header, rows) + (
        "\n  " + "\n  ".join(notes) if notes else "")
