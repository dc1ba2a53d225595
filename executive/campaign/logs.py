"""A flight's two logs read back for its checks: the tlog (every packet, both ways) and the flight log."""

from __future__ import annotations

import json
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
    # pymavlink's indexed reader (mavmmaplog): it knows where each message type lies, so the types no rule reads
    # are skipped, not decoded.
    conn = mavutil.mavmmaplog(str(path))
    try:
        first = conn.recv_msg()
        log.start = first._timestamp if first is not None else 0.0
        conn.rewind()
        wanted = {name for name in conn.name_to_id if name not in UNREAD}
        while wanted and (msg := conn.recv_match(type=wanted)) is not None:
            if msg.get_type() == "BAD_DATA":  # noise the link took for a frame (a CRC that matched by chance)
                continue
            out = (msg.get_srcSystem(), msg.get_srcComponent()) == OURS
            log.packets.append(Packet(msg._timestamp - log.start, out, msg))
        position = conn.name_to_id.get("GLOBAL_POSITION_INT")
        if position is not None:
            conn.f.seek(conn.offsets[position][-1])
            log.last_position = conn.recv_msg()
            if positions:
                conn.rewind()
                log.positions = every_position(conn)
    finally:
        conn.close()
    return log


def every_position(conn: Any) -> list[Any]:
    """Every GLOBAL_POSITION_INT of an indexed tlog reader (pymavlink's mavmmaplog), from where it is."""
    out = []
    while (m := conn.recv_match(type="GLOBAL_POSITION_INT")) is not None:
        out.append(m)
    return out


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
