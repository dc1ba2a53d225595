"""bt-exec leaves: every leaf a tree may name, with its ports, the keys it reads and writes, and its origin."""

from __future__ import annotations

import argparse
import inspect
import json
import re
from typing import Any

from executive.cli.inputs import leaves, report_problems
from executive.cli.options import verbosity
from executive.schema.ports import REQUIRED, KeyPort, type_name
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_COMPLETED
from executive.tree.registry import LeafRegistry

NAME = "leaves"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="list every leaf (bt-exec's, installed plugins', and those FILE names) with its ports",
        allow_abbrev=False)
    p.add_argument("files", nargs="*", metavar="FILE", help="a mission or tree file whose leaves: to take too")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print them as one JSON list")
    out.add_argument("--markdown", action="store_true",
                     help="print the reference page: the node kinds, then each leaf (docs/reference/leaves.md)")
    p.add_argument("--builtin", action="store_true",
                   help="bt-exec's own leaves only, no plugin's (what docs/reference/leaves.md is written from)")
    verbosity(p)
    return p


def _default(value: Any) -> Any:
    if value is REQUIRED:
        return None
    return list(value) if isinstance(value, tuple) else value


def describe(registry: LeafRegistry, name: str) -> dict[str, Any]:
    """One leaf as `leaves --json` prints it."""
    cls = registry[name]
    doc = inspect.cleandoc(cls.__doc__ or "")
    ports, reads, writes = [], [], []
    for port in registry.ports(name):
        if isinstance(port, KeyPort):
            key = {"port": port.name, "key": port.default, "type": type_name(port.of), "doc": port.doc}
            if port.access in ("read", "update"):
                reads.append(key | {"optional": port.optional})
            if port.access in ("write", "update"):
                writes.append(key)
            continue
        ports.append({"name": port.name, "type": port.type.__name__, "expected": port.expected(),
                      "required": port.required, "default": _default(port.default), "doc": port.doc})
    plain = bool(getattr(cls, "plain_behaviour", False))  # a py_trees Behaviour taken as it is: no keys
    telemetry = [] if plain else [{"port": "telemetry", "key": "telemetry", "type": "Snapshot", "doc": "",
                                   "optional": False}]
    return {"name": name, "origin": registry.origin(name), "module": cls.__module__,
            "summary": " ".join(doc.split("\n\n")[0].split()) if doc else "", "doc": doc,
            "acts": bool(getattr(cls, "acts", False)), "roles": [str(r) for r in registry.roles(name)],
            "plain_behaviour": plain, "ports": ports, "reads": telemetry + reads, "writes": writes}


def _text(leaf: dict[str, Any]) -> str:
    head = f"{leaf['name']}  [{leaf['origin']}]" + ("  commands the vehicle" if leaf["acts"] else "")
    lines = [head, f"  {leaf['summary']}" if leaf["summary"] else "  (no docstring)"]
    if leaf["plain_behaviour"]:
        lines.append("  a plain py_trees behaviour: no ports, reads and writes no keys")
    for p in leaf["ports"]:
        default = "required" if p["required"] else f"default {p['default']!r}"
        lines.append(f"  {p['name']}: {p['expected']}, {default}" + (f" — {p['doc']}" if p["doc"] else ""))
    if leaf["reads"]:
        lines.append("  reads: " + ", ".join(f"{k['key']} ({k['type']})" + (" if there" if k["optional"] else "")
                                             for k in leaf["reads"]))
    if leaf["writes"]:
        lines.append("  writes: " + ", ".join(f"{k['key']} ({k['type']})" for k in leaf["writes"]))
    if leaf["roles"]:
        lines.append("  roles: " + ", ".join(leaf["roles"]))
    return "\n".join(lines)


# The subtree is parsed by the loader itself (executive/tree/loader/parse.py), not built from NODE_KINDS.
_SUBTREE_ROW = ("| `subtree` | a path, or `file` (a tree file, relative to this file), `name`, `parameters` | none "
                "| includes another tree file; its parameters are given explicitly (values, or `$name` of this "
                "tree's), those not given take the subtree's defaults, and they do not become this tree's |")


def _cell(text: Any) -> str:
    """Text for one cell of a markdown table: on one line, its pipes escaped."""
    return " ".join(str(text).split()).replace("|", "\\|")


def _inline(text: str) -> str:
    """A docstring's Sphinx roles (:class:`x.Y`) as markdown code."""
    return re.sub(r":(?:mod|func|class|meth|attr|data):`~?([^`]+)`", r"`\1`", text)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, float):
        return f"`{value:g}`"
    return f"`{value}`" if isinstance(value, (int, str)) else f"`{json.dumps(value)}`"


def _paragraph(text: str) -> str:
    """One paragraph of a docstring on one line; one whose lines start with "- " as a markdown list."""
    items: list[str] = []
    for line in text.strip().splitlines():
        line = line.strip()
        if line.startswith("- ") or not items:
            items.append(line)
        else:
            items[-1] += " " + line
    if items[0].startswith("- "):
        return "\n".join(" ".join(item.split()) for item in items)
    return " ".join(text.split())


def _node_kinds() -> list[str]:
    from executive.tree.loader.node_kinds import NODE_KINDS
    lines = ["| kind | keys | children | what it does |", "|---|---|---|---|"]
    for kind, spec in NODE_KINDS.items():
        keys = ", ".join(f"`{p.name}` ({p.expected()}" + (", required" if p.required else
                                                          "" if p.default is None else f", default {_value(p.default)}")
                         + ")" for p in spec.keys)
        children = ", ".join(f"`{k}`" for k in (*spec.extra_nodes, *([spec.children] if spec.children else ())))
        lines.append(f"| `{kind}` | {_cell(keys)} | {children or 'none'} | {_cell(spec.doc)} |")
    lines.append(_SUBTREE_ROW)
    return lines


def _leaf_markdown(leaf: dict[str, Any]) -> list[str]:
    paragraphs = [_paragraph(p) for p in _inline(leaf["doc"]).split("\n\n") if p.strip()]
    out = [f"### {leaf['name']}", "", paragraphs[0] if paragraphs else "(no docstring)", ""]
    facts = ["commands the vehicle (through the vehicle interface)" if leaf["acts"] else "sends nothing to the vehicle"]
    if leaf["roles"]:
        facts.append("roles: " + ", ".join(f"`{r}`" for r in leaf["roles"]))
    if leaf["origin"] != "bt-exec":
        facts.append(f"from {leaf['origin']}")
    out += ["*" + "; ".join(facts) + ".*", ""]
    if leaf["ports"]:
        out += ["| parameter | type and range | default | what |", "|---|---|---|---|"]
        for p in leaf["ports"]:
            default = "required" if p["required"] else _value(p["default"])
            out.append(f"| `{p['name']}` | {_cell(p['expected'])} | {default} | {_cell(p['doc'])} |")
        out.append("")
    out += ["| key port | default key | holds | access | what |", "|---|---|---|---|---|"]
    for access, keys in (("reads", leaf["reads"]), ("writes", leaf["writes"])):
        for k in keys:
            how = access + (" (if there)" if k.get("optional") else "")
            doc = k["doc"] or ("the tick's telemetry snapshot" if k["key"] == "telemetry" else "")
            out.append(f"| `{k['port']}` | `{k['key']}` | `{k['type']}` | {how} | {_cell(doc)} |")
    out.append("")
    out += [p + "\n" for p in paragraphs[1:]]
    return out


def markdown(described: list[dict[str, Any]]) -> str:
    """The leaf and node reference, as ``leaves --markdown`` prints it (docs/reference/leaves.md)."""
    lines = ["# Leaves and node kinds", "",
             "<!-- Written by `bt-exec leaves --markdown --builtin`; do not edit: tests/test_docs.py holds this page "
             "to the command's output. -->", "",
             "Everything here is generated from the ports each class declares and its docstring, so it cannot "
             "drift from the code. [Tree files](../tree-files.md) says how a tree uses them; `bt-exec leaves` "
             "lists the same, with every installed plugin's leaves too.", "",
             "## Node kinds", "",
             "A node is a mapping with one key: a node kind or a leaf name. Every node and every leaf also takes "
             "`name`.", "", *_node_kinds(), "",
             "## Leaves", "",
             "Each leaf's parameters are set in the tree file (`PlanRoute: {altitude_m: $altitude_m}`). Its key "
             "ports are blackboard keys: the tree may give a key another name (`UploadMission: {plan: "
             "high_plan}`). Every leaf reads `telemetry`, the tick's snapshot.", "",
             "| leaf | what it does |", "|---|---|"]
    for leaf in described:
        summary = " ".join(_inline(leaf["summary"]).split())
        lines.append(f"| [`{leaf['name']}`](#{leaf['name'].lower()}) | {_cell(summary)} |")
    lines.append("")
    for leaf in described:
        lines += _leaf_markdown(leaf)
    return "\n".join(lines).rstrip("\n") + "\n"


def run(args: argparse.Namespace) -> int:
    from behaviours import leaf_registry
    from executive.flight.mission_file import load_any
    try:
        registry = leaf_registry() if args.builtin else leaves()
        for path in args.files:
            load_any(path, registry)
    except Problems as exc:
        return report_problems(exc)
    described = [describe(registry, name) for name in registry.names()]
    if args.json:
        print(json.dumps(described, indent=1))
    elif args.markdown:
        print(markdown(described), end="")
    else:
        print("\n\n".join(_text(leaf) for leaf in described))
    return EXIT_COMPLETED
