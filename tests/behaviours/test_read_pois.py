import struct

from behaviours import ReadPOIs
from executive.blackboard import MissionContext
from executive.pois import Poi, PoiSource
from tests.fakes import Status


def test_reads_binary_file(board, tmp_path):
    f = tmp_path / "path.poi"
    f.write_bytes(struct.pack("<dddd", -30.1, -51.1, -30.2, -51.2))
    board.put("mission", MissionContext("m", PoiSource(path=f)))
    b = ReadPOIs()
    assert board.tick(b) == Status.SUCCESS
    assert board.get("pois") == [Poi(-30.1, -51.1), Poi(-30.2, -51.2)]
    assert board.vehicle.sent == []


def test_float32_variant(board, tmp_path):
    f = tmp_path / "path.poi"
    f.write_bytes(struct.pack("<ff", -30.5, -51.5))
    board.put("mission", MissionContext("m", PoiSource(path=f, format="float32")))
    assert board.tick(ReadPOIs()) == Status.SUCCESS
    assert board.get("pois") == [Poi(-30.5, -51.5)]


def test_truncated_file_fails_naming_the_byte_offset(board, tmp_path):
    f = tmp_path / "path.poi"
    f.write_bytes(struct.pack("<ddd", -30.1, -51.1, -30.2))
    board.put("mission", MissionContext("m", PoiSource(path=f)))
    b = ReadPOIs()
    assert board.tick(b) == Status.FAILURE
    assert "byte 16" in b.feedback_message


def test_missing_file_fails(board, tmp_path):
    board.put("mission", MissionContext("m", PoiSource(path=tmp_path / "nope.poi")))
    b = ReadPOIs()
    assert board.tick(b) == Status.FAILURE
    assert "cannot read" in b.feedback_message


def test_inline_list(board):
    board.put("mission", MissionContext("m", PoiSource(inline=(Poi(1.0, 2.0, True),))))
    assert board.tick(ReadPOIs()) == Status.SUCCESS
    assert board.get("pois")[0].photo is True
