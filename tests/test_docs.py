"""docs/ is the reference: every page reachable from mkdocs.yml's nav, the leaf reference generated from the ports,
and the facts users look up (emergency branches, commands, faults, defaults) named where they look."""

import re
from pathlib import Path

import pytest
import yaml

from behaviours import leaf_registry
from executive.campaign.schedule import DEFAULT_RATES, FaultClass
from executive.cli.inputs import leaves
from executive.cli.main import COMMANDS, main
from executive.sim.faults import KINDS
from executive.tree.blackboard import Emergency
from executive.tree.loader.node_kinds import NODE_KINDS
from tests.conftest import ROOT

DOCS = ROOT / "docs"
LEAVES_PAGE = DOCS / "reference" / "leaves.md"


def _page(name: str) -> str:
    return (DOCS / name).read_text()


def nav_pages() -> list[str]:
    """Every page mkdocs.yml's nav names, as paths under docs/."""
    def walk(entries: list) -> list[str]:
        out = []
        for entry in entries:
            value = next(iter(entry.values())) if isinstance(entry, dict) else entry
            out += walk(value) if isinstance(value, list) else [value]
        return out
    return walk(yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"])


def test_every_page_is_in_the_nav_and_every_nav_entry_is_a_page():
    pages = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md"))
    assert sorted(nav_pages()) == pages


def test_the_leaf_reference_is_what_the_command_writes(capsys):
    """docs/reference/leaves.md is `bt-exec leaves --markdown --builtin`: a port, default or docstring changed in
    code and not in the page fails here. Write it again with that command (docs/development.md)."""
    assert main(["leaves", "--markdown", "--builtin"]) == 0
    written = capsys.readouterr().out
    assert written == LEAVES_PAGE.read_text(), \
        "docs/reference/leaves.md is stale: .venv/bin/bt-exec leaves --markdown --builtin > docs/reference/leaves.md"


def test_the_leaf_reference_names_every_leaf_port_and_node_kind():
    text = LEAVES_PAGE.read_text()
    for name, cls in leaf_registry().items():
        section = text[text.index(f"\n### {name}\n"):]
        section = section[:section.find("\n### ", 1) if "\n### " in section[1:] else None]
        for port in cls.ports:
            assert f"| `{port.name}` |" in section, f"{name}.{port.name}"
    for kind in [*NODE_KINDS, "subtree"]:
        assert f"| `{kind}` |" in text
        assert f"| `{kind}` |" in _page("tree-files.md"), f"tree-files.md's node kinds lack {kind}"


def test_every_emergency_branch_is_named():
    for branch in Emergency:
        assert f"(`{branch.value}`)" in _page("tree-files.md"), branch
        assert f"`{branch.value}`" in _page("commands.md"), branch


def test_every_command_fault_and_fault_class_is_documented():
    commands = _page("commands.md")
    for command in COMMANDS:
        assert f"bt-exec {command}" in commands, command
    simulator = _page("simulator.md")
    for kind in KINDS:
        assert f"`{kind}:" in simulator, kind
    campaigns = _page("campaigns.md")
    for fault_class in FaultClass:
        rate = f"`{fault_class.value}` ({DEFAULT_RATES[fault_class]:g})"
        assert re.search(rf"^\| .*{re.escape(rate)}", campaigns, re.M), f"campaigns.md lacks {rate}"


def test_the_mission_schema_gives_the_connection_defaults_the_ports_have():
    from executive.mavlink.link_config import CONNECTION_PORTS
    text = _page("mission-files.md")
    schema = text[text.index("## The schema"):text.index("## Fences on the autopilot")]
    for port in CONNECTION_PORTS:
        if isinstance(port.default, (int, float)) and not isinstance(port.default, bool):
            line = next(x for x in schema.splitlines() if x.strip().startswith(f"{port.name}:"))
            assert f"default {port.default:g}" in line, f"mission-files.md: {port.name} default {port.default:g}"


def test_every_relative_link_and_image_exists():
    """mkdocs build --strict checks these too; this says which one in the fast suite."""
    for page in DOCS.rglob("*.md"):
        for target in re.findall(r"\]\(([^)#:]+)(?:#[^)]*)?\)", page.read_text()):
            assert (page.parent / target).exists(), f"{page.relative_to(ROOT)} links {target}"


def test_mkdocs_yml_names_a_built_in_theme():
    """The build needs no network and no theme package beyond mkdocs itself."""
    theme = yaml.safe_load((ROOT / "mkdocs.yml").read_text())["theme"]["name"]
    assert theme in ("mkdocs", "readthedocs")
    assert Path(ROOT / "docs").is_dir()


def test_leaves_markdown_without_builtin_takes_the_plugins_too(capsys):
    """A plugin author's page: `leaves --markdown` (no --builtin) lists installed plugins' leaves, saying where
    each came from. The example package is installed by README's test command."""
    registry = leaves()
    plugins = [name for name in registry.names() if registry.origin(name) != "bt-exec"]
    if not plugins:
        pytest.skip("no plugin installed (README's test command installs examples/payload)")
    assert main(["leaves", "--markdown"]) == 0
    text = capsys.readouterr().out
    for name in plugins:
        assert f"\n### {name}\n" in text and f"from {registry.origin(name)}" in text


def _operations(app) -> set[tuple[str, str]]:
    return {(r.method, r.resource.canonical) for r in app.router.routes() if r.method != "HEAD"}


def test_the_openapi_description_has_every_route_the_server_has_and_no_other():
    """docs/openapi.yaml against the aiohttp routes of a live API and of `bt-exec view`'s (the recording's)."""
    pytest.importorskip("aiohttp")
    from executive.api.fields import Bind
    from executive.api.server import ApiServer
    from executive.api.state import FlightState
    from executive.tree.requests import RequestInbox
    live = ApiServer(FlightState("m"), RequestInbox(), Bind.parse("127.0.0.1:0"))._app()
    replay = ApiServer(FlightState("m"), RequestInbox(), Bind.parse("127.0.0.1:0"), recording={})._app()
    spec = yaml.safe_load((DOCS / "openapi.yaml").read_text())
    described = {(method.upper(), path) for path, item in spec["paths"].items() for method in item}
    assert described == _operations(live) | _operations(replay)


def test_every_reference_in_the_openapi_description_resolves():
    spec = yaml.safe_load((DOCS / "openapi.yaml").read_text())

    def refs(node):
        if isinstance(node, dict):
            if "$ref" in node:
                yield node["$ref"]
            for value in node.values():
                yield from refs(value)
        elif isinstance(node, list):
            for value in node:
                yield from refs(value)
    for ref in refs(spec):
        target = spec
        for part in ref.removeprefix("#/").split("/"):
            assert part in target, f"openapi.yaml: {ref} does not resolve"
            target = target[part]


def test_the_simulators_home_is_where_the_docs_say():
    from executive.sim.vehicle_state import Config
    home = Config()
    assert f"Its home is {home.home_lat:.4f}, {home.home_lon:.4f} at {home.home_alt_msl:.0f} m above sea level" \
        in _page("simulator.md")
