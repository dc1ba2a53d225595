"""executive.sdk, the one module a leaf author imports: its names are there, and the example plugin
(examples/payload), leaves and tests, imports nothing else of bt-exec's."""

from __future__ import annotations

import ast

import executive.sdk as sdk
from tests.conftest import ROOT

EXAMPLE = ROOT / "examples" / "payload"
OURS = ("executive", "behaviours")


def test_it_names_what_a_leaf_and_its_tests_need():
    needed = {"Leaf", "Status", "Port", "reads", "writes", "updates", "Snapshot", "VehicleInterface",
              "CommandHandle", "TransferHandle", "ParameterHandle", "CommandResult", "TransferResult",
              "ParamResult", "RetriedCommand", "Step", "Board", "FakeVehicle", "flying", "snapshot"}
    assert needed <= set(sdk.__all__)
    assert all(hasattr(sdk, name) for name in sdk.__all__)


def test_the_fake_vehicle_is_a_vehicle_interface_from_its_own_module():
    assert sdk.VehicleInterface.__module__ == "executive.vehicle.interface"
    assert sdk.Board().vehicle.__class__ is sdk.FakeVehicle


def _bt_exec_imports(path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
            [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
        yield from ((name, node.lineno) for name in names if name.split(".")[0] in OURS)


def test_the_example_plugin_imports_only_the_sdk():
    files = sorted((EXAMPLE / "bt_exec_payload").glob("*.py")) + sorted((EXAMPLE / "tests").glob("*.py"))
    assert len(files) >= 5
    others = [f"{p.relative_to(ROOT)}:{line} {name}" for p in files for name, line in _bt_exec_imports(p)
              if name != "executive.sdk"]
    assert others == []


def test_the_check_sees_an_internal_import(tmp_path):
    leaf = tmp_path / "leaf.py"
    leaf.write_text("import os\nfrom executive.sdk import Leaf\nfrom behaviours.base import Status\n"
                    "import executive.tree.testing\nfrom . import sibling\n")
    assert list(_bt_exec_imports(leaf)) == [("executive.sdk", 2), ("behaviours.base", 3),
                                            ("executive.tree.testing", 4)]
