"""`bt-exec render`: the survey's tree drawn with graphviz, every node named, statuses from a log."""

import json
import shutil

import pytest

from behaviours import leaf_registry
from executive.cli.main import main
from executive.flight.mission_file import load_mission
from executive.tree.loader.build import labelled, resolved
from tests.conftest import ROOT

SURVEY = ROOT / "missions" / "survey.yaml"
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz's dot program is not installed "
                               "(README's test command installs it)")


def _names():
    m = load_mission(SURVEY, leaf_registry())
    return [name for _, name in labelled(resolved(m.tree, m.parameters, m.registry), m.registry)]


@needs_dot
def test_the_survey_svg_names_every_node(tmp_path, capsys):
    out = tmp_path / "survey.svg"
    assert main(["render", str(SURVEY), "-o", str(out)]) == 0
    svg = out.read_text().replace("&#45;", "-")  # graphviz writes "-" as an entity
    assert svg.startswith("<?xml") and "<svg" in svg
    names = _names()
    assert len(names) == 43  # the MissionReplaced guard, "To the ground", the "Landed" after an abort, and the
    # ground changes: "Standing by" with its ChangeOnGround, and "Last changes"; SetReturnAltitude
    for name in names:
        assert f">{name}<" in svg or f">{name} " in svg or f" {name}<" in svg, name
    assert "subtree emergency.yaml" in svg  # the subtree is a labelled cluster
    assert "guard: battery_low" in svg and "BatteryLow" in svg and "remaining_pct 25 %" in svg
    assert "{-} Preflight" in svg and "[o] Survey" in svg  # memory and reactive shown


@needs_dot
@pytest.mark.parametrize("fmt", ["png", "pdf"])
def test_other_formats(tmp_path, fmt):
    out = tmp_path / f"survey.{fmt}"
    assert main(["render", str(SURVEY), "-o", str(out)]) == 0
    assert out.read_bytes()[:4] in (b"\x89PNG", b"%PDF")


def test_a_tree_file_shows_its_parameters_as_references(tmp_path):
    out = tmp_path / "tree.dot"
    assert main(["render", str(ROOT / "trees" / "survey.yaml"), "-o", str(out)]) == 0
    dot = out.read_text()
    assert "altitude_m $altitude_m" in dot and "shape=octagon" in dot and "fillcolor=orange" in dot


def test_without_the_dot_program_the_dot_file_is_written(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert main(["render", str(SURVEY), "-o", str(tmp_path / "a.dot")]) == 0
    assert main(["render", str(SURVEY), "-o", str(tmp_path / "b.svg")]) == 2
    err = capsys.readouterr().err
    assert "apt-get install graphviz" in err and (tmp_path / "b.dot").exists() and not (tmp_path / "b.svg").exists()


def test_at_colours_each_node_by_its_status_at_that_tick(tmp_path):
    log = tmp_path / "run.jsonl"
    log.write_text("\n".join(json.dumps(r) for r in [
        {"t": 0, "tick": 1, "nodes": {"Survey": "RUNNING", "WaitStandby": "RUNNING", "LinkLost": "FAILURE"}},
        {"t": 1, "tick": 2, "nodes": {"WaitStandby": "SUCCESS", "ReadPOIs": "SUCCESS"}},
        {"t": 2, "tick": 3, "nodes": {"PlanRoute": "FAILURE", "Survey": "FAILURE"}},
        {"t": 2, "tick": 3, "summary": {"result": "aborted"}},
    ]) + "\n")
    out = tmp_path / "at.dot"
    assert main(["render", str(SURVEY), "-o", str(out), "--at", f"{log}:1"]) == 0
    dot = out.read_text()
    assert "tick 1 of run.jsonl" in dot
    assert "WaitStandby\ntimeout_s 120 s\n[RUNNING]" in dot and "ReadPOIs\n[INVALID]" in dot
    assert main(["render", str(SURVEY), "-o", str(out), "--at", str(log)]) == 0  # the last tick
    dot = out.read_text()
    assert "tick 3 of" in dot and "[FAILURE]" in dot and "color=red" in dot


def test_bad_inputs_are_exit_2(tmp_path, capsys):
    assert main(["render", str(SURVEY), "-o", str(tmp_path / "x.jpg")]) == 2
    bad = tmp_path / "bad.jsonl"
    bad.write_text("not json\n")
    assert main(["render", str(SURVEY), "-o", str(tmp_path / "x.dot"), "--at", str(bad)]) == 2
    assert "bad.jsonl:1: not a JSON line" in capsys.readouterr().err
