"""Strict, early validation: every broken file gives exit 2 and file:line:col."""

import re
import struct
import textwrap

import pytest

from behaviours import leaf_registry
from executive.cli.main import main
from executive.flight.mission_file import load_mission
from tests.conftest import ROOT

TREE_OK = """\
parameters:
  altitude_m: float
root:
  sequence:
    memory: true
    children:
      - WaitStandby: {timeout_s: 30}
      - ReadPOIs
      - BuildMission: {altitude_m: $altitude_m}
"""


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def _mission(tmp_path, extra="", tree="tree.yaml", params="  altitude_m: 40\n"):
    return _write(tmp_path, "m.yaml", f"name: t\ntree: {tree}\npois:\n  - [-30.1, -51.1]\n"
                                      f"parameters:\n{params}{extra}")


def check(path, capsys):
    code = main(["check", str(path)])
    return code, capsys.readouterr().err


def test_shipped_missions_and_trees_validate(capsys):
    for f in ["missions/survey.yaml", "missions/inspect.yaml", "trees/survey.yaml", "trees/emergency.yaml"]:
        assert main(["check", str(ROOT / f)]) == 0, capsys.readouterr().err


def test_a_good_mission(tmp_path, capsys):
    _write(tmp_path, "tree.yaml", TREE_OK)
    code, err = check(_mission(tmp_path), capsys)
    assert code == 0, err


@pytest.mark.parametrize("tree, where, words", [
    ("root:\n  sequence: {memory: true, children: [Nope]}\n", (2, 39), ["unknown node 'Nope'", "WaitStandby"]),
    ("root:\n  WaitStandby: {timeout: 3}\n", (2, 17), ["no parameter 'timeout'", "timeout_s"]),
    ("root:\n  BuildMission: {}\n", (2, 3), ["needs parameter 'altitude_m'"]),
    ("root:\n  WaitStandby: {timeout_s: soon}\n", (2, 28), ["timeout_s must be a number", "'soon'"]),
    ("root:\n  sequence:\n    children: [WaitStandby]\n", (3, 5), ["needs key 'memory'"]),
    ("root:\n  sequence:\n    memory: true\n    kids: [WaitStandby]\n", (4, 5), ["unknown key 'kids'"]),
    ("root:\n  WaitStandby: {timeout_s: 1\n", (3, 1), ["YAML syntax error"]),
    ("root: WaitStandby\nroot: ReadPOIs\n", (2, 1), ["duplicate key 'root'"]),
    ("rooot: WaitStandby\n", (1, 1), ["unknown key 'rooot'"]),
    ("root:\n  WaitStandby: {timeout_s: $nope}\n", (2, 28), ["$nope is not a parameter"]),
    ("root:\n  oneshot: {policy: always, child: ReadPOIs}\n", (2, 21), ["policy must be one of"]),
    ("root:\n  subtree: missing.yaml\n", (2, 12), ["subtree file", "does not exist"]),
    # A tag on a key, found by the mutation property test: once a traceback from PyYAML's constructor.
    ("root:\n  !!python/object WaitStandby: {}\n", (2, 3), ["bad key", "python/object"]),
    ("root:\n  WaitStandby: {timeout_s: !!timestamp 2001-13-45}\n", (2, 28), ["bad value", "month"]),
])
def test_broken_trees(tmp_path, capsys, tree, where, words):
    p = _write(tmp_path, "t.yaml", tree)
    code, err = check(p, capsys)
    assert code == 2
    m = re.search(r"t\.yaml:(\d+):(\d+): (.*)", err)
    assert m, err
    assert (int(m.group(1)), int(m.group(2))) == where, err
    for w in words:
        assert w in err


def test_include_cycle(tmp_path, capsys):
    _write(tmp_path, "a.yaml", "root:\n  subtree: b.yaml\n")
    _write(tmp_path, "b.yaml", "root:\n  sequence: {memory: false, children: [{subtree: a.yaml}]}\n")
    code, err = check(tmp_path / "a.yaml", capsys)
    assert code == 2
    assert "include cycle: a.yaml -> b.yaml -> a.yaml" in err
    assert re.search(r"b\.yaml:2:\d+:", err)


def test_every_error_is_reported_at_once(tmp_path, capsys):
    p = _write(tmp_path, "t.yaml", "root:\n  sequence:\n    memory: maybe\n    children: [Nope, WaitStandby: {x: 1}]\n")
    code, err = check(p, capsys)
    assert code == 2
    assert err.count("t.yaml:") == 3, err


@pytest.mark.parametrize("extra, params, words", [
    ("", "  altitud_m: 40\n", ["parameter 'altitud_m' is not declared", "missing parameter 'altitude_m'"]),
    ("", "  altitude_m: high\n", ["altitude_m must be a number"]),
    ("", "  altitude_m: 0\n", ["tree.yaml:9:36: BuildMission: altitude_m must be a number from 1",
                            "(from $altitude_m at", "m.yaml:6:15)"]),
    ("tick_hz: fast\n", "  altitude_m: 40\n", ["tick_hz must be a number"]),
    ("connection: {url: /dev/ttyAMA0, baud: fast}\n", "  altitude_m: 40\n", ["baud must be a whole number"]),
    ("connection: {port: /dev/ttyAMA0}\n", "  altitude_m: 40\n", ["unknown key 'port' in connection"]),
    ("colour: red\n", "  altitude_m: 40\n", ["unknown key 'colour' in mission"]),
])
def test_broken_missions(tmp_path, capsys, extra, params, words):
    _write(tmp_path, "tree.yaml", TREE_OK)
    code, err = check(_mission(tmp_path, extra=extra, params=params), capsys)
    assert code == 2
    assert re.search(r"m\.yaml:\d+:\d+", err), err
    for w in words:
        assert w in err, err


def test_missing_tree_file(tmp_path, capsys):
    code, err = check(_mission(tmp_path, tree="nowhere.yaml"), capsys)
    assert code == 2 and "m.yaml:2:7: tree file nowhere.yaml does not exist" in err


def test_bad_inline_pois(tmp_path, capsys):
    _write(tmp_path, "tree.yaml", TREE_OK)
    p = _write(tmp_path, "m.yaml", "name: t\ntree: tree.yaml\npois:\n  - [-30.1, -51.1]\n  - [95, 1]\n"
                                   "  - {lat: 1}\nparameters: {altitude_m: 40}\n")
    code, err = check(p, capsys)
    assert code == 2
    assert "m.yaml:5:5: PoI 2: latitude 95.0 is outside -90..90" in err
    assert "m.yaml:6:5: PoI 3: expected" in err


def test_truncated_poi_file_names_the_byte_offset(tmp_path, capsys):
    _write(tmp_path, "tree.yaml", TREE_OK)
    (tmp_path / "path.poi").write_bytes(struct.pack("<ddd", -30.0, -51.0, -30.1))
    p = _write(tmp_path, "m.yaml", "name: t\ntree: tree.yaml\npois: {file: path.poi}\nparameters: {altitude_m: 40}\n")
    code, err = check(p, capsys)
    assert code == 2
    assert "path.poi: byte 16: 24 bytes is not a whole number of float64 (lat, lon) pairs" in err
    assert "(pois at " in err and "m.yaml:3:14" in err


def test_run_with_bad_input_exits_2_without_connecting(tmp_path, capsys):
    p = _write(tmp_path, "t.yaml", "name: t\ntree: 3\n")
    assert main(["run", str(p), "--connect", "udpout:127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert "needs key 'pois'" in err and "waiting" not in err


def test_parameters_reach_the_leaves(tmp_path):
    _write(tmp_path, "tree.yaml", TREE_OK)
    m = load_mission(_mission(tmp_path, params="  altitude_m: 55\n"), leaf_registry())
    root = m.build()
    build = next(n for n in root.iterate() if n.name == "BuildMission")
    assert build.p.altitude_m == 55.0


def test_inspect_reuses_the_survey_tree():
    survey = load_mission(ROOT / "missions" / "survey.yaml", leaf_registry())
    inspect = load_mission(ROOT / "missions" / "inspect.yaml", leaf_registry())
    assert survey.tree.path.resolve() == inspect.tree.path.resolve()
    assert inspect.parameters["end"] == "land" and inspect.parameters["photo"] is True


def test_a_typo_in_a_mission_key_does_not_hide_the_other_errors(tmp_path, capsys):
    _write(tmp_path, "tree.yaml", TREE_OK)
    code, err = check(_mission(tmp_path, extra="colour: red\ntick_hz: fast\n", params="  altitude_m: high\n"),
                      capsys)
    assert code == 2
    for w in ("unknown key 'colour' in mission", "tick_hz must be a number", "altitude_m must be a number"):
        assert w in err, err


# -- ports wired to blackboard keys -------------------------------------------------
TWO_PLANS = """\
root:
  sequence:
    memory: true
    children:
      - ReadPOIs
      - BuildMission: {altitude_m: 30, plan: low_plan}
      - BuildMission: {altitude_m: 60, plan: high_plan}
      - UploadMission: {plan: %s}
"""


def test_a_remapped_key_lets_two_plans_coexist(tmp_path, capsys):
    p = _write(tmp_path, "t.yaml", TWO_PLANS % "high_plan")
    code, err = check(p, capsys)
    assert code == 0, err
    from executive.tree.loader.build import build_tree
    from executive.tree.loader.parse import load_tree
    tree = load_tree(p, leaf_registry())
    root = build_tree(tree, {}, leaf_registry())
    upload = next(n for n in root.iterate() if n.name == "UploadMission")
    assert upload.bb.remappings["/plan"] == "/high_plan"
    assert upload.p.plan == "high_plan"


def test_a_key_nothing_writes_is_an_error_at_its_place(tmp_path, capsys):
    code, err = check(_write(tmp_path, "t.yaml", TWO_PLANS % "mid_plan"), capsys)
    assert code == 2
    assert re.search(r"t\.yaml:8:31: UploadMission reads key 'mid_plan' \(port plan\), which nothing in this "
                     r"tree writes; written here: .*low_plan \(BuildMission at .*t\.yaml:6:9\)", err), err


@pytest.mark.parametrize("leaf, words", [
    ("UploadMission: {plan: pois}", ["UploadMission.plan reads 'pois' as MissionPlan, but ReadPOIs at",
                                     "writes list[Poi]"]),
    ("BuildMission: {plan: pois, altitude_m: 30}", ["BuildMission at", "writes 'pois' as MissionPlan, but ReadPOIs at",
                                                    "writes list[Poi]"]),
    ("MonitorMission: {plan: mission}", ["MonitorMission.plan holds MissionPlan; key 'mission' is the runner's "
                                         "MissionContext"]),
    ("ReadPOIs: {pois: telemetry}", ["key 'telemetry' is the runner's"]),
    ("ReadPOIs: {pois: 3 plans}", ["pois must be a blackboard key name"]),
])
def test_a_key_of_the_wrong_type_or_name(tmp_path, capsys, leaf, words):
    tree = f"root:\n  sequence:\n    memory: true\n    children:\n      - ReadPOIs\n" \
           f"      - BuildMission: {{altitude_m: 30}}\n      - {leaf}\n"
    code, err = check(_write(tmp_path, "t.yaml", tree), capsys)
    assert code == 2
    for w in words:
        assert w in err, err


# -- parameters: defaults from the ports, subtrees given theirs explicitly --------------
def test_an_undeclared_default_comes_from_the_port(tmp_path):
    _write(tmp_path, "tree.yaml", "parameters:\n  altitude_m: {}\n  wait_s: {doc: how long}\nroot:\n"
                                  "  sequence:\n    memory: true\n    children:\n"
                                  "      - WaitStandby: {timeout_s: $wait_s}\n      - ReadPOIs\n"
                                  "      - BuildMission: {altitude_m: $altitude_m}\n")
    m = load_mission(_mission(tmp_path), leaf_registry())
    decl = m.tree.parameters["wait_s"]
    assert decl.type is float and decl.default == 120.0 and decl.default_from.startswith("WaitStandby.timeout_s")
    assert m.tree.parameters["altitude_m"].required  # BuildMission.altitude_m has no default
    assert m.parameters["wait_s"] == 120.0


def test_ports_that_disagree_on_a_default_need_one_in_the_tree(tmp_path, capsys):
    tree = "parameters:\n  t: {}\nroot:\n  sequence:\n    memory: true\n    children:\n" \
           "      - WaitStandby: {timeout_s: $t}\n      - Arm: {timeout_s: $t}\n"
    code, err = check(_write(tmp_path, "t.yaml", tree), capsys)
    assert code == 2
    assert "t.yaml:2:3: parameter 't' has no default of its own and its ports disagree" in err, err
    assert "WaitStandby.timeout_s at" in err and "defaults to 120.0" in err and "defaults to 60.0" in err


def test_a_parameter_with_no_type_and_no_port(tmp_path, capsys):
    code, err = check(_write(tmp_path, "t.yaml", "parameters:\n  x: {}\nroot: WaitStandby\n"), capsys)
    assert code == 2
    assert "parameter 'x' says no type and feeds no port" in err


SUB = "parameters:\n  wait_s: {}\n  fix: {}\nroot:\n  WaitStandby: {timeout_s: $wait_s, min_fix_type: $fix}\n"


def test_a_subtree_takes_its_parameters_explicitly(tmp_path):
    _write(tmp_path, "sub.yaml", SUB)
    _write(tmp_path, "tree.yaml", "parameters:\n  altitude_m: {}\n  w: {}\nroot:\n  sequence:\n"
                                  "    memory: true\n    children:\n"
                                  "      - subtree: {file: sub.yaml, parameters: {wait_s: $w, fix: 4}}\n"
                                  "      - ReadPOIs\n      - BuildMission: {altitude_m: $altitude_m}\n")
    m = load_mission(_mission(tmp_path, params="  altitude_m: 40\n  w: 7\n"), leaf_registry())
    assert set(m.tree.parameters) == {"altitude_m", "w"}  # the subtree's do not leak into this tree
    wait = next(params for kind, params in m.leaves() if kind == "WaitStandby")
    assert wait["timeout_s"] == 7.0 and wait["min_fix_type"] == 4


@pytest.mark.parametrize("given, words", [
    ("{wait_s: 1, fix: 3, colour: 2}", ["subtree sub.yaml has no parameter 'colour'"]),
    ("{wait_s: soon}", ["subtree sub.yaml: wait_s must be a number"]),
])
def test_broken_subtree_parameters(tmp_path, capsys, given, words):
    _write(tmp_path, "sub.yaml", SUB)
    p = _write(tmp_path, "t.yaml", f"root:\n  subtree: {{file: sub.yaml, parameters: {given}}}\n")
    code, err = check(p, capsys)
    assert code == 2
    for w in words:
        assert w in err, err


def test_a_mission_cannot_set_a_subtree_parameter_its_tree_does_not_pass(tmp_path, capsys):
    _write(tmp_path, "sub.yaml", SUB)
    _write(tmp_path, "tree.yaml", "parameters:\n  altitude_m: {}\nroot:\n  sequence:\n    memory: true\n"
                                  "    children:\n      - subtree: sub.yaml\n      - ReadPOIs\n"
                                  "      - BuildMission: {altitude_m: $altitude_m}\n")
    code, err = check(_mission(tmp_path, params="  altitude_m: 40\n  wait_s: 3\n"), capsys)
    assert code == 2
    assert "parameter 'wait_s' is not declared by tree tree.yaml" in err


def test_the_shipped_trees_restate_no_port_default():
    """Each default lives in one place, the port: tree files declare none."""
    import yaml
    for path in sorted((ROOT / "trees").glob("*.yaml")):
        for name, decl in (yaml.safe_load(path.read_text()).get("parameters") or {}).items():
            assert not (isinstance(decl, dict) and "default" in decl), f"{path.name}: {name} restates a default"


def test_one_parameter_passed_to_subtrees_that_disagree_on_its_default(tmp_path, capsys):
    _write(tmp_path, "a.yaml", "parameters:\n  wait_s: {type: float, default: 5}\nroot:\n"
                               "  WaitStandby: {timeout_s: $wait_s}\n")
    _write(tmp_path, "b.yaml", "parameters:\n  wait_s: {type: float, default: 7}\nroot:\n"
                               "  WaitStandby: {timeout_s: $wait_s}\n")
    p = _write(tmp_path, "t.yaml", "parameters:\n  w: {}\nroot:\n  sequence:\n    memory: true\n    children:\n"
                                   "      - subtree: {file: a.yaml, parameters: {wait_s: $w}}\n"
                                   "      - subtree: {file: b.yaml, parameters: {wait_s: $w}}\n")
    code, err = check(p, capsys)
    assert code == 2
    assert "t.yaml:2:3: parameter 'w' has no default of its own and its ports disagree" in err, err
    assert "a.yaml parameter wait_s" in err and "b.yaml parameter wait_s" in err


def test_a_bad_setting_and_a_bad_parameter_are_both_said_in_one_run(tmp_path, capsys):
    # Once a wrong tick_hz hid every leaf's port check: the user fixed one error to meet the next.
    _write(tmp_path, "tree.yaml", TREE_OK)
    code, err = check(_mission(tmp_path, extra="tick_hz: 0\n", params="  altitude_m: -40\n"), capsys)
    assert code == 2 and "tick_hz must be a number from 0.1 to 1000" in err, err
    assert "BuildMission: altitude_m must be a number from 1 to 10000, not -40.0" in err, err
