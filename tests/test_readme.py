"""README is the user's first screen: it must name every leaf, port, node kind, command and fault."""

import re

from behaviours import REGISTRY
from executive.cli import COMMANDS
from executive.loader import NODE_KINDS
from executive.sim.faults import KINDS
from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()


def test_opens_with_the_two_commands():
    blocks = re.findall(r"```sh\n(.*?)\n```", README, re.S)
    assert "bt-exec missions/survey.yaml --sim" in blocks[0] and "pip install -e ." in blocks[0]
    assert "pip install -e '.[test]'" in blocks[1] and "pytest" in blocks[1]


def test_every_leaf_and_port_is_documented():
    for name, cls in REGISTRY.items():
        row = next((line for line in README.splitlines() if line.startswith(f"| `{name}` |")), None)
        assert row, f"{name} missing from README"
        for port in cls.ports:
            assert f"`{port.name}`" in row, f"{name}.{port.name} missing from README"


def test_every_node_kind_command_and_fault_is_documented():
    for kind in NODE_KINDS:
        assert f"| `{kind}` |" in README
    for command in COMMANDS:
        assert f"bt-exec {command}" in README or command == "run"
    for kind in KINDS:
        assert f"`{kind}:" in README
