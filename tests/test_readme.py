"""README is the user's first screen: it must name every leaf, port, node kind, command and fault."""

import re

from behaviours import leaf_registry
from executive.cli.main import COMMANDS
from executive.schema.ports import KeyPort
from executive.sim.faults import KINDS
from executive.tree.blackboard import Emergency
from executive.tree.loader.node_kinds import NODE_KINDS
from tests.conftest import ROOT

README = (ROOT / "README.md").read_text()


def test_opens_with_the_two_commands():
    blocks = re.findall(r"```sh\n(.*?)\n```", README, re.S)
    assert "bt-exec missions/survey.yaml --sim" in blocks[0] and "pip install -e ." in blocks[0]
    assert "pip install -e '.[test]'" in blocks[1] and "pytest" in blocks[1]


def _default_text(port) -> str | None:
    """How README writes a port's default: `timeout_s` (1.5), `verify` (true), `plan` (key `mission_plan`)."""
    if isinstance(port, KeyPort):
        return f"`{port.name}` (key `{port.default}`)"
    if isinstance(port.default, bool):
        return f"`{port.name}` ({str(port.default).lower()})"
    if isinstance(port.default, (int, float)):
        return f"`{port.name}` ({port.default:g}"
    return None


def test_every_leaf_and_port_is_documented_with_its_default():
    """README's leaf table is held to the ports: a default changed in code and not in README fails."""
    for name, cls in leaf_registry().items():
        row = next((line for line in README.splitlines() if line.startswith(f"| `{name}` |")), None)
        assert row, f"{name} missing from README"
        for port in cls.ports:
            assert f"`{port.name}`" in row, f"{name}.{port.name} missing from README"
            text = _default_text(port)
            if text is not None and not port.required:
                assert text in row, f"README gives {name}.{port.name} another default than {port.default!r}"


def test_every_emergency_branch_is_named():
    for branch in Emergency:
        assert f"`{branch.value}`" in README, branch


def test_every_node_kind_command_and_fault_is_documented():
    for kind in NODE_KINDS:
        assert f"| `{kind}` |" in README
    for command in COMMANDS:
        assert f"bt-exec {command}" in README or command == "run"
    for kind in KINDS:
        assert f"`{kind}:" in README


def test_the_mission_schema_gives_the_connection_defaults_the_ports_have():
    from executive.mavlink.link_config import CONNECTION_PORTS
    schema = README[README.index("## Mission files"):README.index("## Tree files")]
    for port in CONNECTION_PORTS:
        if isinstance(port.default, (int, float)) and not isinstance(port.default, bool):
            line = next(x for x in schema.splitlines() if x.strip().startswith(f"{port.name}:"))
            assert f"default {port.default:g}" in line, f"README's {port.name} default is not {port.default:g}"


def test_the_set_up_commands_work_with_sudo_and_as_root_without_it():
    commands = [line for line in README.splitlines() if "apt-get install" in line and ".venv/bin/" in line][:2]
    assert len(commands) == 2
    for command in commands:
        assert "sudo apt-get" not in command.replace("$(command -v sudo) apt-get", "")
