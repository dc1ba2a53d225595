"""A flight's two logs read back for its checks: the tlog (every packet, both ways) and the flight log."""

from __future__ import annotations

import heapq
import json
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.mavlink.mavutil_v2 import mavutil

mavlink = mavutil.mavlink
OURS = (1, mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)  # the executive's sysid and compid (LinkConfig's defaults)
# The autopilot's telemetry that no rule reads, and that the executive never sends: not decoded (over half of a
# flight's packets, GLOBAL_POSITION_INT at 10 Hz the most). Of GLOBAL_POSITION_INT only the last is read.
UNREAD = frozenset({
    "GLOBAL_POSITION_INT", "GPS_RAW_INT", "EKF_STATUS_REPORT", "HOME_POSITION", "ATTITUDE", "ATTITUDE_QUATERNION",
    "LOCAL_POSITION_NED", "VFR_HUD", "RAW_IMU", "SCALED_IMU2", "SCALED_IMU3", "SCALED_PRESSURE", "SCALED_PRESSURE2",
    "SERVO_OUTPUT_RAW", "RC_CHANNELS", "RC_CHANNELS_RAW", "NAV_CONTROLLER_OUTPUT", "POWER_STATUS", "MEMINFO", "AHRS",
    "AHRS2", "SIMSTATE", "VIBRATION", "TERRAIN_REPORT", "POSITION_TARGET_GLOBAL_INT", "POSITION_TARGET_LOCAL_NED",
    "ATTITUDE_TARGET", "ESC_TELEMETRY_1_TO_4", "GPS_GLOBAL_ORIGIN", "ALTITUDE",
    "HIGHRES_IMU", "ESTIMATOR_STATUS", "ODOMETRY", "UTM_GLOBAL_POSITION", "LINK_NODE_STATUS", "WIND"})


@dataclass
class Packet:
    t: float  # seconds since the first packet of the tlog
    out: bool  # sent by the executive
    msg: Any


@dataclass
class Tlog:
    packets: list[Packet] = field(default_factory=list)
    whole: bool = True
    problem: str | None = None
    start: float = 0.0  # the first packet's time, seconds since the epoch
    last_position: Any = None  # the autopilot's last GLOBAL_POSITION_INT
    positions: list[Any] = field(default_factory=list)  # every GLOBAL_POSITION_INT, when asked for (read_tlog)

    def sent(self) -> list[Packet]:
        return [p for p in self.packets if p.out]


def read_tlog(path: Path, positions: bool = False) -> Tlog:
    """Every packet of a tlog; ``whole`` says whether its records (an 8-byte time, then one MAVLink frame) run to
    the end of the file with no record cut short. ``positions``: every GLOBAL_POSITION_INT too (``positions``),
    read from the same pass over the file's index."""
    log = Tlog()
    try:
        data = path.read_bytes()
    except OSError as exc:
        return Tlog(whole=False, problem=f"no tlog: {exc.strerror}")
    problem = _frames_problem(data)
    if problem:
        log.whole, log.problem = False, problem
    if not data:
        return log
    # pymavlink's indexed reader (mavmmaplog) knows where each message type lies: the types no rule reads are
    # skipped, and the rest decoded where they lie by pymavlink's decoder (MAVLink.decode: its CRC and fields),
    # without the reader's per-message bookkeeping (flight modes, parameters, sequence counts), a third the cost.
    conn = mavutil.mavmmaplog(str(path))
    try:
        log.start = int.from_bytes(data[:8], "big") * 1.0e-6 if conn.offsets else 0.0  # its first record's time
        wanted = [conn.offsets[i] for name, i in conn.name_to_id.items() if name not in UNREAD]
        for msg in _decoded(conn, data, heapq.merge(*wanted)):
            out = (msg.get_srcSystem(), msg.get_srcComponent()) == OURS
            log.packets.append(Packet(msg._timestamp - log.start, out, msg))
        position = conn.name_to_id.get("GLOBAL_POSITION_INT")
        if positions:
            log.positions = every_position(conn, data)
        if position is not None:  # the last record's, as pymavlink's reader reads it (None: cut short, broken)
            log.last_position = next(_decoded(conn, data, conn.offsets[position][-1:]), None)
    finally:
        conn.close()
    return log


def _decoded(conn: Any, data: bytes, offsets: Iterable[int]) -> Iterator[Any]:
    """The message of each tlog record at ``offsets`` (its 8-byte time, big-endian microseconds since the epoch,
    as pymavlink's mavlogfile reads it, in ``_timestamp``), decoded by ``conn``'s pymavlink; a frame it will not
    take (a CRC that fails, a signature it cannot check) is left out, as the reader's BAD_DATA is."""
    mav = conn.mav
    for offset in offsets:
        frame = offset + 8
        if data[frame] == mavlink.PROTOCOL_MARKER_V2:
            size = 12 + data[frame + 1] + (13 if data[frame + 2] & mavlink.MAVLINK_IFLAG_SIGNED else 0)
        else:
            size = 8 + data[frame + 1]
        try:
            msg = mav.decode(bytearray(data[frame:frame + size]))
        except mavlink.MAVError:
            continue
        msg._timestamp = int.from_bytes(data[offset:frame], "big") * 1.0e-6
        yield msg


def every_position(conn: Any, data: bytes) -> list[Any]:
    """Every GLOBAL_POSITION_INT of the tlog ``data``, which pymavlink's indexed reader ``conn`` has indexed."""
    position = conn.name_to_id.get("GLOBAL_POSITION_INT")
    return [] if position is None else list(_decoded(conn, data, conn.offsets[position]))


def _frames_problem(data: bytes) -> str | None:
    """Why ``data`` is no whole tlog, or None: each record's length is its frame's (MAVLink 1 or 2, signed)."""
    offset = 0
    while offset < len(data):
        if offset + 10 > len(data):
            return f"a record cut short at byte {offset}"
        marker, length = data[offset + 8], data[offset + 9]
        if marker == mavlink.PROTOCOL_MARKER_V2:
            size = 12 + length + (13 if data[offset + 10] & mavlink.MAVLINK_IFLAG_SIGNED else 0)
        elif marker == mavlink.PROTOCOL_MARKER_V1:
            size = 8 + length
        else:
            return f"no MAVLink frame at byte {offset + 8}"
        offset += 8 + size
    return None if offset == len(data) else f"the last record cut short ({offset - len(data)} bytes missing)"


def read_flight_log(path: Path) -> tuple[list[dict[str, Any]], str | None]:
    """The flight log's records, and what is wrong with it as a whole (None: header first, summary last)."""
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        return [], f"no flight log: {exc.strerror}"
    records: list[dict[str, Any]] = []
    for number, line in enumerate(lines, start=1):
        try:
            records.append(json.loads(line))
        except ValueError:
            return records, f"line {number} is no JSON (cut short?)"
    if not records or "header" not in records[0]:
        return records, "no header on its first line"
    if "summary" not in records[-1]:
        return records, "no summary on its last line"
    return records, None
