"""YAML as a user writes it (issue 31, items 13 and 15): YAML 1.2's floats are numbers, and a file that is not UTF-8
is refused with how to save it, by its file and line."""

from __future__ import annotations

import pytest

from executive.cli.main import main
from executive.schema.yaml_source import Problems, load, loads
from tests.conftest import ROOT


@pytest.mark.parametrize(("text", "value"), [
    ("1.5e3", 1500.0), ("1e3", 1000.0), ("-.5", -0.5), ("+2.E-3", 0.002), ("1.0e+12", 1e12), ("1.5", 1.5),
    ("12", 12), ("0x1F", 31), ("1_000", 1000), ("-7", -7),
    ("e5", "e5"), ("1e", "1e"), ("1.5e3x", "1.5e3x"), ("'1.5e3'", "1.5e3"), ('"1e3"', "1e3"), ("!!str 1e3", "1e3"),
    ("1e+", "1e+"), (".", "."), ("inf", "inf"),
])
def test_yaml_1_2_floats_are_numbers_and_ints_and_strings_stay_what_they_are(text, value):
    got = loads(f"a: {text}\n", "m.yaml").value["a"].value
    assert got == value and type(got) is type(value), (text, got)


def test_an_altitude_written_1_5e3_is_the_number_it_is(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    path.write_text(f"name: x\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: [[-30.0724, -51.1194]]\n"
                    "parameters: {altitude_m: 1.5e3, max_altitude_m: 120}\n")
    assert main(["check", str(path)]) == 2  # a number now, held to the fence's ceiling
    err = capsys.readouterr().err
    assert "PoI 1: altitude 1500 m is above the geofence ceiling max_altitude_m 120 m" in err, err
    path.write_text(path.read_text().replace("1.5e3", "2.5e1"))
    assert main(["check", str(path)]) == 0, capsys.readouterr().err


@pytest.mark.parametrize(("data", "encoding"), [
    ("name: x\ntree: t.yaml\n".encode("utf-16"), "UTF-16"),  # with its byte-order mark, as Notepad saves it
    ("name: x\ntree: t.yaml\n".encode("utf-16-le"), "UTF-16"),
    ("name: x\ntree: caf\u00e9\n".encode("latin-1"), "Windows-1252 or Latin-1"),
])
def test_a_mission_or_tree_not_in_utf_8_says_save_it_as_utf_8(tmp_path, capsys, data, encoding):
    path = tmp_path / "m.yaml"
    path.write_bytes(data)
    with pytest.raises(Problems) as refused:
        load(path)
    line = 2 if encoding.startswith("Windows") else 1
    assert str(refused.value) == (f"{path}:{line}: text in {encoding}, not UTF-8: save it as UTF-8 (a text "
                                  f"editor's encoding UTF-8) and read it again")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert "save it as UTF-8" in err and "codec" not in err, err
    tree = tmp_path / "t.yaml"
    tree.write_bytes("root:\n  Wait: {seconds: 1}\n".encode("utf-16"))
    path.write_text("name: x\ntree: t.yaml\npois: [[-30.0724, -51.1194]]\n")
    assert main(["check", str(path)]) == 2
    assert f"{tree}:1: text in UTF-16, not UTF-8: save it as UTF-8" in capsys.readouterr().err
