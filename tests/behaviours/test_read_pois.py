import struct

from behaviours import ReadPOIs
from executive.mission.pois import PoiSource
from executive.mission.types import Poi
from executive.tree.blackboard import MissionContext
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


def test_a_mission_file_with_use_mission_hands_on_its_items(board, tmp_path):
    f = tmp_path / "m.waypoints"
    f.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30.07\t-51.11\t10\t1\n"
                 "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t30\t1\n2\t0\t3\t16\t0\t0\t0\t0\t-30.08\t-51.12\t30\t1\n")
    board.put("mission", MissionContext("m", PoiSource(path=f, use="mission")))
    b = ReadPOIs()
    assert board.tick(b) == Status.SUCCESS
    assert board.get("file_mission").items[0].command == 22 and len(board.get("pois")) == 1
    assert "2 items as they are" in b.feedback_message
    board.put("mission", MissionContext("m", PoiSource(path=f, use="pois")))
    assert board.tick(ReadPOIs()) == Status.SUCCESS and board.get("file_mission") is None


def test_the_document_read_at_load_is_what_flies(board, tmp_path):
    from executive.mission.files import MissionDocument
    doc = MissionDocument(tmp_path / "gone.poi", "float64", (Poi(-30.5, -51.5),))
    board.put("mission", MissionContext("m", PoiSource(path=tmp_path / "gone.poi"), document=doc))
    assert board.tick(ReadPOIs()) == Status.SUCCESS and board.get("pois") == [Poi(-30.5, -51.5)]
