"""bt-exec report --tlog with a file that is no tlog (issue 31: `--tlog missions/path.poi` was exit 0, its track
silently the flight log's): exit 2, saying it is not a tlog; a real tlog still gives the track."""

import struct

import pytest

pytest.importorskip("matplotlib")

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.cli.main import main
from executive.review.report import ReportError, tlog_track
from tests.conftest import ROOT

HEADER = '{"t": 0.0, "time": 1000.0, "tick": 0, "header": {"mission": "m", "pois_source": "p.csv"}}\n'


def _tlog(path, positions):
    """A tlog as ground stations write one: each packet after its time, microseconds, 8 bytes big-endian."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    data = b""
    for i, (lat, lon) in enumerate(positions):
        msg = mavlink.MAVLink_global_position_int_message(i * 100, int(lat * 1e7), int(lon * 1e7), 0, 20_000,
                                                          0, 0, 0, 0)
        data += struct.pack(">Q", (1000 + i) * 1_000_000) + msg.pack(mav)
    path.write_bytes(data)


@pytest.mark.parametrize("name, body", [("path.poi", None), ("empty.tlog", b""), ("text.tlog", b"lat,lon\n1,2\n" * 50)])
def test_a_file_with_no_mavlink_packets_is_no_tlog(name, body, tmp_path, capsys):
    tlog = ROOT / "missions" / "path.poi" if body is None else tmp_path / name
    if body is not None:
        tlog.write_bytes(body)
    with pytest.raises(ReportError, match=r"not a tlog .*: no MAVLink packets in it"):
        tlog_track(tlog, 0.0)
    log = tmp_path / "f.jsonl"
    log.write_text(HEADER)
    out = tmp_path / "r.html"
    assert main(["report", str(log), "--tlog", str(tlog), "-o", str(out)]) == 2
    assert f"bt-exec: {tlog}: not a tlog" in capsys.readouterr().err and not out.exists()


def test_a_tlog_gives_the_track(tmp_path):
    tlog = tmp_path / "f.tlog"
    _tlog(tlog, [(-30.07, -51.12), (-30.071, -51.121)])
    track, alt = tlog_track(tlog, 0.0)
    assert [(round(lat, 4), round(lon, 4)) for _, lat, lon in track] == [(-30.07, -51.12), (-30.071, -51.121)]
    assert [a for _, a in alt] == [20.0, 20.0]
