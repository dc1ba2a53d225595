"""``bt-exec check`` reads bt-exec's leaves from the ports index and builds no tree: it says exactly what the full
build says (every leaf's class imported, the tree built) over every tree and mission shipped and a corpus of bad
input (the loader's and the bad-input tests' own cases), and imports no leaf's module."""

import os
import subprocess
import sys
import textwrap

import pytest

import executive.cli.check
import executive.flight.mission_file
from behaviours import index, leaf_registry
from executive.cli.main import main
from executive.tree.loader.build import build_tree
from executive.tree.plugins import register_entry_points
from tests.conftest import ROOT
from tests.executive.cli.test_bad_input_never_flies import CASES as NEVER_FLIES
from tests.executive.tree import test_loader


def _cases(test):
    return next(m for m in test.pytestmark if m.name == "parametrize").args[1]


def _full_registry():
    registry = leaf_registry(from_index=False)
    register_entry_points(registry)
    return registry


def _checked(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def _both(argv, capsys, monkeypatch):
    """(check as it runs, check by the full build) of ``argv``: exit code, stdout, stderr."""
    indexed = _checked(argv, capsys)
    with monkeypatch.context() as m:
        m.setattr(executive.cli.check, "leaves", _full_registry)
        m.setattr(executive.flight.mission_file, "check_build", build_tree)
        built = _checked(argv, capsys)
    return indexed, built


SHIPPED = sorted(str(p.relative_to(ROOT)) for folder in ("missions", "trees", "examples/payload/missions",
                                                         "examples/payload/trees")
                 for p in (ROOT / folder).glob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED)
def test_a_shipped_file_checks_as_the_full_build_does(path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    indexed, built = _both(["check", path], capsys, monkeypatch)
    assert indexed == built


def _write(folder, files):
    for name, body in files.items():
        if isinstance(body, bytes):
            (folder / name).write_bytes(body)
        else:
            (folder / name).write_text(textwrap.dedent(body))


# A plugin's leaf (a leaves: file) whose constructor refuses more than its ports do: built, as before.
PICKY = '''
from executive.sdk import Leaf, Port, PortError, Status

class Picky(Leaf):
    """Refuses low above high. Reads telemetry. SUCCESS always."""
    ports = (Port("low", float, 0.0), Port("high", float, 1.0))

    def __init__(self, name=None, **params):
        super().__init__(name, **params)
        if self.p.low > self.p.high:
            raise PortError(f"low ({self.p.low:g}) must not be above high ({self.p.high:g})")

    def update(self):
        return Status.SUCCESS
'''
TREE = "leaves: [picky.py]\nroot:\n  sequence:\n    memory: true\n    children:\n      - WaitStandby\n" \
       "      - Picky: {low: $low}\nparameters:\n  low: float\n"

BAD = {
    **{f"tree {n}": ({"t.yaml": tree}, "t.yaml")
       for n, (tree, _, _) in enumerate(_cases(test_loader.test_broken_trees))},
    **{f"mission {n}": ({"tree.yaml": test_loader.TREE_OK,
                         "m.yaml": "name: t\ntree: tree.yaml\npois:\n  - [-30.1, -51.1]\n"
                                   f"parameters:\n{params}{extra}"}, "m.yaml")
       for n, (extra, params, _) in enumerate(_cases(test_loader.test_broken_missions))},
    **{f"key {n}": ({"t.yaml": "root:\n  sequence:\n    memory: true\n    children:\n      - ReadPOIs\n"
                               f"      - BuildMission: {{altitude_m: 30}}\n      - {leaf}\n"}, "t.yaml")
       for n, (leaf, _) in enumerate(_cases(test_loader.test_a_key_of_the_wrong_type_or_name))},
    **{f"never flies: {name}": (files, flown) for name, (files, flown, _, _) in NEVER_FLIES.items()},
    "a plugin leaf's own refusal": ({"picky.py": PICKY, "tree.yaml": TREE,
                                     "m.yaml": "name: t\ntree: tree.yaml\npois: [[-30.1, -51.1]]\n"
                                               "parameters: {low: 5}\n"}, "m.yaml"),
    "a plugin leaf taken": ({"picky.py": PICKY, "tree.yaml": TREE,
                             "m.yaml": "name: t\ntree: tree.yaml\npois: [[-30.1, -51.1]]\nparameters: {low: 0.5}\n"},
                            "m.yaml"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_is_said_as_the_full_build_says_it(case, tmp_path, capsys, monkeypatch):
    files, checked = BAD[case]
    _write(tmp_path, files)
    indexed, built = _both(["check", str(tmp_path / checked)], capsys, monkeypatch)
    assert indexed == built
    assert indexed[0] == (0 if case == "a plugin leaf taken" else 2), indexed


# What check reads a tree without: the leaves' modules, the blackboard's mission context and the API's requests
# (the runner's keys name them as text), the route's solver, a flight's progress and upload report, the vehicle
# interface (the example plugin's leaves name it for their annotations only).
NOT_LOADED = sorted({m for m, _ in index.LEAF_CLASSES} | {"executive.tree.blackboard", "executive.tree.requests",
                                                          "executive.mission.route.solver",
                                                          "executive.mission.progress",
                                                          "executive.vehicle.interface"})


def test_check_imports_no_leaf_module():
    code = ("import sys, executive.cli.main; code = executive.cli.main.main(['check', 'missions/survey.yaml']); "
            f"print(code, sorted(m for m in {NOT_LOADED!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "0 []"
