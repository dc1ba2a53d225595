"""A new file format is one module and one registration: this module is that module.

The test-only format below (``tpoi``: a ``TPOI 1`` header line, then ``lat lon [name]`` rows) is registered in one
place, the fixture, and every part of the executive that reads or writes files uses it: the content sniffing of
``auto``, ``--format``, a mission's ``pois: {format: ...}``, ``bt-exec show``, ``bt-exec upload``,
``bt-exec check``'s telling a PoI
file from a mission, ``bt-exec plan -o`` and the writer's choice by suffix. Unregistered, it is gone.
"""

from __future__ import annotations

import json

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.cli.main import main
from executive.mission.files import FORMATS, SUFFIXES, WRITERS, SourceItem, read_mission_file, write_mission_file
from executive.mission.files.document import MissionDocument
from executive.mission.files.format import Content, Format
from executive.mission.files.registry import register, unregister
from executive.mission.files.written import Written
from executive.mission.types import Poi, check_poi_position
from executive.schema.yaml_source import Problems, SchemaError
from tests.conftest import ROOT, sim_url

HEADER = "TPOI 1"


def _read(content: Content) -> MissionDocument:
    assert content.text is not None
    pois = []
    for number, row in enumerate(content.text.splitlines()[1:], start=2):
        fields = row.split(maxsplit=2)
        where = f"{content.path}:{number}"
        try:
            lat, lon = float(fields[0]), float(fields[1])
        except (IndexError, ValueError):
            raise SchemaError(where, f"expected 'lat lon [name]', got {row!r}") from None
        problem = check_poi_position(lat, lon)
        if problem:
            raise SchemaError(where, problem)
        pois.append(Poi(lat, lon, name=fields[2] if len(fields) > 2 else None, where=where))
    return MissionDocument(content.path, "tpoi", tuple(pois))


def _write(written: Written) -> str:
    rows = [f"{it.params[4]:.7f} {it.params[5]:.7f}" for it in written.items
            if it.command == mavlink.MAV_CMD_NAV_WAYPOINT]
    return "\n".join([HEADER, *rows]) + "\n"


TPOI = Format("tpoi", "TPOI 1 text: a 'TPOI 1' line, then lat lon [name] rows", _read, suffixes=(".tpoi",),
              sniff=lambda c: c.text is not None and c.text.startswith(HEADER), write=_write, writes=(".tpoi",),
              title="a TPOI file")


@pytest.fixture
def tpoi():
    register(TPOI)
    yield TPOI
    unregister(TPOI)


def _file(tmp_path, name="pts.dat", rows=("-30.0724 -51.1194 tower", "-30.0730 -51.1180")):
    path = tmp_path / name
    path.write_text("\n".join([HEADER, *rows]) + "\n")
    return path


def test_its_name_suffix_and_writer_are_known(tpoi):
    assert "tpoi" in FORMATS and FORMATS["tpoi"] == tpoi.label
    assert SUFFIXES[".tpoi"] == "tpoi" and WRITERS[".tpoi"] == "tpoi"
    assert list(WRITERS)[:4] == [".waypoints", ".txt", ".plan", ".kml"]  # the built-in ones, in their order


def test_auto_tells_it_by_its_content(tpoi, tmp_path):
    doc = read_mission_file(_file(tmp_path))  # not by its name: .dat
    assert doc.format == "tpoi" and [(p.lat, p.lon, p.name) for p in doc.pois] == [
        (-30.0724, -51.1194, "tower"), (-30.0730, -51.1180, None)]
    assert doc.pois[1].where == f"{tmp_path / 'pts.dat'}:3"
    assert read_mission_file(_file(tmp_path), "tpoi").pois == doc.pois


def test_its_errors_name_the_file_and_line(tpoi, tmp_path):
    path = _file(tmp_path, rows=("-30.0724 -51.1194", "-30.07 east"))
    with pytest.raises(Problems) as exc:
        read_mission_file(path)
    assert str(exc.value).startswith(f"{path}:3: expected 'lat lon [name]'")


def test_other_formats_are_still_told_apart(tpoi, tmp_path):
    wpl = tmp_path / "m.txt"
    wpl.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30.07\t-51.11\t10\t1\n")
    assert read_mission_file(wpl).format == "wpl"
    with pytest.raises(Problems, match="is text \\(tpoi\\), not binary float64"):
        read_mission_file(_file(tmp_path), "float64")


def test_show_reads_it_and_takes_its_name(tpoi, tmp_path, capsys):
    path = _file(tmp_path)
    assert main(["show", str(path), "--format", "tpoi", "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert shown["format"] == "tpoi" and [p["name"] for p in shown["pois"]] == ["tower", None]
    bad = _file(tmp_path, "bad.tpoi", rows=("north",))
    assert main(["show", str(bad)]) == 2 and f"{bad}:2: " in capsys.readouterr().err


def test_upload_sends_its_pois_told_by_content_or_by_format(tpoi, tmp_path, make_sim, capsys):
    for given in ([], ["--format", "tpoi"]):
        sim = make_sim()
        code = main(["upload", str(_file(tmp_path)), *given, "--connect", sim_url(sim), "--altitude", "25", "--json"])
        out = json.loads(capsys.readouterr().out)
        assert code == 0 and out["result"] == "accepted" and out["verified"] is True, out
        waypoints = [i for i in sim.model.mission if i.command == mavlink.MAV_CMD_NAV_WAYPOINT]
        assert [(round(i.x / 1e7, 4), round(i.y / 1e7, 4), i.z) for i in waypoints[-2:]] == [
            (-30.0724, -51.1194, 25), (-30.0730, -51.1180, 25)]


def test_every_format_option_offers_it(tpoi, capsys):
    for command in ("show", "upload"):
        assert main([command, "--help"]) == 0
        assert "tpoi" in capsys.readouterr().out, command


def test_a_mission_names_it_and_check_knows_its_files(tpoi, tmp_path, capsys):
    _file(tmp_path, "pts.tpoi")
    mission = tmp_path / "m.yaml"
    mission.write_text(f"name: t\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: {{file: pts.tpoi, format: tpoi}}\n"
                       "parameters: {altitude_m: 30}\n")
    assert main(["check", str(mission)]) == 0, capsys.readouterr().err
    assert main(["check", str(tmp_path / "pts.tpoi")]) == 2
    assert "a PoI or mission file, not a mission or tree YAML" in capsys.readouterr().err


def test_plan_and_the_writer_write_it_by_its_suffix(tpoi, tmp_path, capsys):
    out = tmp_path / "planned.tpoi"
    assert main(["plan", str(ROOT / "missions" / "survey.yaml"), "--home=-30.0732,-51.1178", "-o", str(out)]) == 0
    assert len(read_mission_file(out).pois) == 10
    items = [SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, 6, (0, 0, 0, 0, -30.07, -51.11, 40))]
    assert write_mission_file(tmp_path / "w.TPOI", items, None) is tpoi
    assert [(p.lat, p.lon) for p in read_mission_file(tmp_path / "w.TPOI").pois] == [(-30.07, -51.11)]


def test_unregistered_it_is_gone(tmp_path, capsys):
    assert "tpoi" not in FORMATS and ".tpoi" not in SUFFIXES and ".tpoi" not in WRITERS
    with pytest.raises(Problems, match="text in no format bt-exec reads"):
        read_mission_file(_file(tmp_path))
    assert main(["show", str(_file(tmp_path)), "--format", "tpoi"]) == 2
    assert "invalid choice: 'tpoi' (choose from 'auto', 'float64'," in capsys.readouterr().err
    assert main(["upload", str(_file(tmp_path)), "--format", "tpoi", "--connect", "udpout:127.0.0.1:9"]) == 2
    assert "invalid choice: 'tpoi'" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"cannot write \.tpoi"):
        write_mission_file(tmp_path / "w.tpoi", [], None)
