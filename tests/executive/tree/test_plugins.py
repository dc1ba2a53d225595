"""Users' own leaves (executive.tree.plugins): a file's ``leaves:``, a package's entry points, clashes and broken
plugins as exit 2 naming them, and ``bt-exec leaves``."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from executive.cli.main import main
from executive.flight.mission_file import load_any
from executive.schema.yaml_source import Problems
from tests.conftest import ROOT

LEAF = '''
from behaviours.base import Leaf, Status
from executive.schema.ports import Port, writes


class CountTicks(Leaf):
    """Counts its ticks; SUCCESS after ``ticks``."""

    ports = (Port("ticks", int, 3, "ticks before SUCCESS", minimum=1),
             writes("count", "tick_count", of=int, doc="ticks so far"))

    def initialise(self) -> None:
        self._n = 0

    def update(self) -> Status:
        self._n += 1
        self.bb.count = self._n
        return Status.SUCCESS if self._n >= self.p.ticks else Status.RUNNING
'''


def _tree(folder: Path, leaves: str, body: str = "CountTicks: {ticks: 2}") -> Path:
    (folder / "tree.yaml").write_text(f"leaves: [{leaves}]\nroot:\n  {body}\n")
    return folder / "tree.yaml"


def _leaves(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli", "leaves", *args], capture_output=True, text=True,
                          timeout=60, cwd=ROOT, env={**os.environ, **(env or {})})


def test_a_py_file_beside_the_tree_gives_leaves_validated_like_ours(tmp_path, capsys):
    (tmp_path / "counting.py").write_text(LEAF)
    tree = load_any(_tree(tmp_path, "counting.py"), _registry())
    assert tree.root.kind == "CountTicks"
    assert main(["leaves", str(tmp_path / "tree.yaml"), "--json"]) == 0
    leaf = next(x for x in json.loads(capsys.readouterr().out) if x["name"] == "CountTicks")
    assert leaf["origin"] == "counting.py (leaves: of tree.yaml)"
    assert leaf["summary"] == "Counts its ticks; SUCCESS after ``ticks``."
    assert leaf["ports"] == [{"name": "ticks", "type": "int", "expected": "a whole number >= 1", "required": False,
                              "default": 3, "doc": "ticks before SUCCESS"}]
    assert leaf["writes"] == [{"port": "count", "key": "tick_count", "type": "int", "doc": "ticks so far"}]
    # Its ports are checked with file:line, as ours are.
    _tree(tmp_path, "counting.py", "CountTicks: {ticks: 0}")
    with pytest.raises(Problems, match=r"tree.yaml:3:\d+: .*ticks must be a whole number >= 1, not 0"):
        load_any(tmp_path / "tree.yaml", _registry())


def _registry():
    from executive.cli.inputs import leaves
    return leaves()


def test_a_leaf_named_as_one_of_ours_names_both_origins(tmp_path, capsys):
    (tmp_path / "mine.py").write_text(LEAF.replace("class CountTicks", "class Arm"))
    assert main(["check", str(_tree(tmp_path, "mine.py", "Arm"))]) == 2
    err = capsys.readouterr().err
    assert "tree.yaml:1:10: leaf 'Arm' from mine.py (leaves: of tree.yaml) clashes with the leaf 'Arm' from " \
           "bt-exec" in err, err


@pytest.mark.parametrize("source, said", [
    ("import no_such_module_anywhere\n", "leaves: broken.py cannot be imported: ModuleNotFoundError: No module "
                                         "named 'no_such_module_anywhere' (broken.py:1)"),
    ("def (:\n", "leaves: broken.py cannot be imported: SyntaxError"),
    ("raise RuntimeError('camera not found')\n", "RuntimeError: camera not found (broken.py:1)"),
    ("X = 1\n", "leaves: broken.py defines no leaf class"),
])
def test_a_plugin_that_cannot_be_taken_is_exit_2_naming_it_never_a_traceback(tmp_path, capsys, source, said):
    (tmp_path / "broken.py").write_text(source)
    assert main(["render", str(_tree(tmp_path, "broken.py")), "-o", str(tmp_path / "t.svg")]) == 2
    err = capsys.readouterr().err
    assert said in err and "Traceback" not in err and "tree.yaml:1:10" in err, err


def test_a_missing_file_and_a_missing_module_are_named(tmp_path, capsys):
    assert main(["check", str(_tree(tmp_path, "nothere.py, no_such_pkg.leaves"))]) == 2
    err = capsys.readouterr().err
    assert f"leaves: nothere.py is not a file (looked for {tmp_path}/nothere.py)" in err
    assert "leaves: no_such_pkg.leaves cannot be imported: ModuleNotFoundError" in err


def _distribution(site: Path, module_source: str, entry: str) -> dict[str, str]:
    """An installed package as pip leaves one: its module, and a dist-info with its entry points."""
    (site / "acme_leaves.py").write_text(module_source)
    info = site / "acme_leaves-1.2.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: acme-leaves\nVersion: 1.2\n")
    (info / "entry_points.txt").write_text(f"[bt_exec.leaves]\n{entry}\n")
    return {"PYTHONPATH": f"{site}{os.pathsep}{ROOT}"}


def test_an_installed_packages_entry_point_registers_its_leaves_with_the_package_named(tmp_path):
    env = _distribution(tmp_path, LEAF, "counting = acme_leaves")
    out = _leaves("--json", env=env)
    assert out.returncode == 0, out.stderr
    leaf = next(x for x in json.loads(out.stdout) if x["name"] == "CountTicks")
    assert leaf["origin"] == "package acme-leaves 1.2 (entry point counting = acme_leaves)"
    text = _leaves(env=env).stdout
    assert "CountTicks  [package acme-leaves 1.2" in text and "ticks: a whole number >= 1, default 3" in text
    # A class named directly is registered under the entry point's name.
    direct = tmp_path / "direct"
    direct.mkdir()
    env = _distribution(direct, LEAF, "Counter = acme_leaves:CountTicks")
    names = [x["name"] for x in json.loads(_leaves("--json", env=env).stdout)]
    assert "Counter" in names and "CountTicks" not in names


def test_a_broken_entry_point_is_exit_2_for_every_command_that_reads_trees(tmp_path):
    env = _distribution(tmp_path, "import camera_sdk_missing\n", "cam = acme_leaves")
    for args in (["leaves"], ["check", str(ROOT / "missions" / "survey.yaml")]):
        out = subprocess.run([sys.executable, "-m", "executive.cli", *args], capture_output=True, text=True,
                             timeout=60, cwd=ROOT, env={**os.environ, **env})
        assert out.returncode == 2, out
        assert "bt-exec plugin: package acme-leaves 1.2 (entry point cam = acme_leaves): cannot import it: " \
               "ModuleNotFoundError: No module named 'camera_sdk_missing'" in out.stderr, out.stderr
        assert "Traceback" not in out.stderr


def test_leaves_lists_ours_with_ports_keys_and_roles(capsys):
    assert main(["leaves", "--json"]) == 0
    by_name = {x["name"]: x for x in json.loads(capsys.readouterr().out)}
    assert {"Arm", "UploadMission", "MonitorMission"} <= set(by_name)
    plan_route = by_name["PlanRoute"]
    assert plan_route["origin"] == "bt-exec" and plan_route["roles"] == ["plan_route"]
    pois = next(r for r in plan_route["reads"] if r["port"] == "pois")
    assert {k: v for k, v in pois.items() if k != "doc"} == {"port": "pois", "key": "pois", "type": "list[Poi]",
                                                             "optional": False}
    assert by_name["Arm"]["acts"] is True
    assert textwrap.dedent(by_name["Arm"]["doc"]).startswith("Arms the vehicle")


PLAIN = '''
import py_trees


class Beep(py_trees.behaviour.Behaviour):
    """Beeps once: SUCCESS."""

    def setup(self):  # no **kwargs: the runner's setup(vehicle=...) must not reach it
        self.ready = True

    def update(self):
        return py_trees.common.Status.SUCCESS if self.ready else py_trees.common.Status.FAILURE
'''


def test_a_plain_py_trees_behaviour_is_a_leaf_with_no_ports_and_no_keys(tmp_path, capsys):
    from executive.tree.loader.build import build_tree
    from executive.tree.testing import FakeVehicle

    (tmp_path / "beep.py").write_text(PLAIN)
    registry = _registry()
    tree = load_any(_tree(tmp_path, "beep.py", "Beep"), registry)
    assert tree.root.kind == "Beep"
    root = build_tree(tree, {}, registry)
    root.setup(vehicle=FakeVehicle())  # as the runner's BehaviourTree.setup(vehicle=...) does
    root.tick_once()
    assert root.status.name == "SUCCESS" and root.name == "Beep"
    # A parameter is refused as for any leaf with no ports.
    _tree(tmp_path, "beep.py", "Beep: {loud: true}")
    with pytest.raises(Problems, match="Beep has no parameter 'loud'; it takes: name"):
        load_any(tmp_path / "tree.yaml", _registry())
    _tree(tmp_path, "beep.py", "Beep")
    assert main(["leaves", str(tmp_path / "tree.yaml"), "--json"]) == 0
    leaf = next(x for x in json.loads(capsys.readouterr().out) if x["name"] == "Beep")
    assert leaf["acts"] is False and leaf["ports"] == [] and leaf["reads"] == [] and leaf["writes"] == []
    assert leaf["plain_behaviour"] is True and leaf["summary"] == "Beeps once: SUCCESS."
    assert main(["leaves", str(tmp_path / "tree.yaml")]) == 0
    assert "a plain py_trees behaviour: no ports, reads and writes no keys" in capsys.readouterr().out
    assert main(["render", str(tmp_path / "tree.yaml"), "-o", str(tmp_path / "t.svg")]) == 0
    assert "Beep" in (tmp_path / "t.svg").read_text()


def test_a_leaves_file_with_no_leaf_names_each_class_it_skipped(tmp_path, capsys):
    (tmp_path / "broken.py").write_text(
        "import py_trees\n\n"
        "class Camera:\n    pass\n\n"
        "class Shoot(py_trees.behaviour.Behaviour):\n"
        "    def __init__(self, name, camera):\n        super().__init__(name)\n\n"
        "    def update(self):\n        return py_trees.common.Status.SUCCESS\n\n"
        "class Half(py_trees.behaviour.Behaviour):\n    pass\n\n"
        "class Both(py_trees.composites.Sequence):\n    pass\n")
    assert main(["check", str(_tree(tmp_path, "broken.py", "Shoot"))]) == 2
    err = capsys.readouterr().err
    assert "tree.yaml:1:10: leaves: broken.py defines no leaf class" in err, err
    assert "Camera: not a py_trees Behaviour" in err and "Both: a composite or decorator, not a leaf" in err
    assert "Shoot: its constructor cannot be called as Shoot(name=...): (name, camera)" in err
    assert "Half: abstract: update not defined" in err


def test_unknown_node_says_when_a_leaves_file_skipped_that_class(tmp_path, capsys):
    (tmp_path / "mixed.py").write_text(PLAIN + "\n\nclass Shoot(py_trees.behaviour.Behaviour):\n"
                                               "    def __init__(self, camera):\n        super().__init__('x')\n\n"
                                               "    def update(self):\n        return None\n")
    assert main(["check", str(_tree(tmp_path, "mixed.py", "Shoot"))]) == 2
    err = capsys.readouterr().err
    assert "unknown node 'Shoot' (mixed.py defines Shoot but it is not a leaf: its constructor cannot be called " \
           "as Shoot(name=...): (camera))" in err, err


@pytest.mark.parametrize("group", ["bt_exec.leaves", "console_scripts", "pytest11"])
def test_the_entry_point_reader_finds_what_importlib_metadata_finds(group):
    from importlib.metadata import entry_points as scanned

    from executive.tree.entry_points import entry_points as read

    def seen(eps):
        return sorted((e.name, e.value, e.dist.name, e.dist.version) for e in eps)
    assert seen(read(group)) == seen(scanned(group=group))


# What `bt-exec check` of a mission reading a binary PoI file has no use for: importlib.metadata's whole scan (and
# the email parser it reads metadata with), the readers of the formats it does not read, the SDK's testing fakes,
# and the dataclasses of a flight and of writing a file: the telemetry snapshot (49 fields), the run's result,
# what a format's writer is given.
UNUSED_AT_CHECK = ("importlib.metadata", "email", "zipfile", "csv", "xml.parsers.expat", "executive.tree.testing",
                   "executive.mavlink.snapshot", "executive.tree.run_result", "executive.mission.files.written")


def test_check_loads_neither_the_metadata_scan_nor_what_it_does_not_read(tmp_path):
    env = _distribution(tmp_path, LEAF, "counting = acme_leaves")
    probe = ("import sys; from executive.cli.main import main; code = main(['check', 'missions/survey.yaml']); "
             f"print(sorted(m for m in sys.modules if m.startswith({UNUSED_AT_CHECK!r})))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, cwd=ROOT,
                         env={**os.environ, **env})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]", out.stdout
