"""The check's tlog reader decodes each wanted record where pymavlink's index puts it: it must read what pymavlink's
plain reader reads, less its BAD_DATA (a CRC that fails), with the same times, signed frames and MAVLink 1 too."""

from __future__ import annotations

from pathlib import Path

from executive.campaign.logs import OURS, read_tlog
from executive.mavlink.mavutil_v2 import mavutil

mavlink = mavutil.mavlink
T0 = 1_767_225_600.0


def _record(t: float, frame: bytes) -> bytes:
    return round(t * 1e6).to_bytes(8, "big") + frame


def _tlog(path: Path) -> list[tuple[float, str]]:
    """A tlog of both sides' frames, one with its CRC broken; what a reader must find in it (time, type)."""
    ours = mavlink.MAVLink(None, srcSystem=OURS[0], srcComponent=OURS[1])
    autopilot = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    signed = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    signed.signing.secret_key, signed.signing.link_id, signed.signing.sign_outgoing = bytes(range(32)), 0, True
    from pymavlink.dialects.v10 import ardupilotmega as mavlink1
    v1 = mavlink1.MAVLink(None, srcSystem=1, srcComponent=1)
    frames = [
        (0.0, ours.heartbeat_encode(mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
         .pack(ours), "HEARTBEAT"),
        (0.1, autopilot.global_position_int_encode(100, -300_722_000, -511_197_000, 40_000, 30_000, 0, 0, 0, 0)
         .pack(autopilot), "GLOBAL_POSITION_INT"),
        (0.2, autopilot.sys_status_encode(0, 0, 0, 0, 12_000, 0, 80, 0, 0, 0, 0, 0, 0).pack(autopilot),
         "SYS_STATUS"),
        (0.3, ours.command_long_encode(1, 1, mavlink.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0).pack(ours),
         "COMMAND_LONG"),
        (0.4, signed.statustext_encode(mavlink.MAV_SEVERITY_INFO, b"signed").pack(signed), "STATUSTEXT"),
        (0.5, v1.statustext_encode(mavlink.MAV_SEVERITY_INFO, b"mavlink 1").pack(v1), "STATUSTEXT"),
        (0.6, autopilot.global_position_int_encode(700, -300_722_100, -511_197_100, 41_000, 31_000, 0, 0, 0, 0)
         .pack(autopilot), "GLOBAL_POSITION_INT"),
    ]
    broken = bytearray(autopilot.sys_status_encode(0, 0, 0, 0, 11_000, 0, 70, 0, 0, 0, 0, 0, 0).pack(autopilot))
    broken[-1] ^= 0xFF  # its CRC: pymavlink's BAD_DATA
    records = [_record(T0 + t, frame) for t, frame, _ in frames]
    records.insert(3, _record(T0 + 0.25, bytes(broken)))
    path.write_bytes(b"".join(records))
    return [(round(t, 6), kind) for t, _, kind in frames]


def _plain(path: Path) -> list[tuple[float, str, tuple[int, int], bytes]]:
    conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega", robust_parsing=True)
    out = []
    try:
        while (msg := conn.recv_match()) is not None:
            if msg.get_type() != "BAD_DATA":
                out.append((round(msg._timestamp, 6), msg.get_type(), (msg.get_srcSystem(), msg.get_srcComponent()),
                            bytes(msg.get_msgbuf())))
    finally:
        conn.close()
    return out


def test_the_indexed_reader_reads_what_pymavlinks_plain_reader_does_less_a_broken_crc(tmp_path):
    path = tmp_path / "flight.tlog"
    expected = _tlog(path)
    plain = _plain(path)
    log = read_tlog(path, positions=True)
    assert log.whole and log.problem is None and log.start == T0
    got = [(round(log.start + p.t, 6), p.msg.get_type(), (p.msg.get_srcSystem(), p.msg.get_srcComponent()),
            bytes(p.msg.get_msgbuf())) for p in log.packets]
    assert got == [m for m in plain if m[1] != "GLOBAL_POSITION_INT"]  # positions are not packets (UNREAD)
    assert [p.out for p in log.packets] == [m[2] == OURS for m in got]
    assert [(round(m._timestamp, 6), bytes(m.get_msgbuf())) for m in log.positions] == \
        [(m[0], m[3]) for m in plain if m[1] == "GLOBAL_POSITION_INT"]
    assert log.last_position.lat == -300_722_100
    assert [(t, kind) for t, kind in expected] == [(round(m[0] - T0, 6), m[1]) for m in plain]  # less the broken
    unasked = read_tlog(path)
    assert unasked.positions == [] and unasked.last_position.lat == -300_722_100


def test_an_empty_tlog_reads_as_no_packets(tmp_path):
    path = tmp_path / "flight.tlog"
    path.write_bytes(b"")
    log = read_tlog(path, positions=True)
    assert log.packets == [] and log.positions == [] and log.last_position is None and log.whole


def test_a_last_position_cut_short_is_no_last_position_whether_or_not_every_one_is_asked_for(tmp_path):
    path = tmp_path / "flight.tlog"
    _tlog(path)
    path.write_bytes(path.read_bytes()[:-3])  # the last record, a GLOBAL_POSITION_INT, cut short
    for positions in (True, False):
        log = read_tlog(path, positions=positions)
        assert not log.whole and "cut short" in (log.problem or "")
        assert log.last_position is None  # as pymavlink's reader has no message there
        assert [m.lat for m in log.positions] == ([-300_722_000] if positions else [])
