"""bt-exec leaves: every leaf a tree may name, with its ports, the keys it reads and writes, and its origin."""

from __future__ import annotations

import argparse
import inspect
import json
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
    p.add_argument("--json", action="store_true", help="print them as one JSON list")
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


def run(args: argparse.Namespace) -> int:
    from executive.tree.loader.mission_file import load_any
    try:
        registry = leaves()
        for path in args.files:
            load_any(path, registry)
    except Problems as exc:
        return report_problems(exc)
    described = [describe(registry, name) for name in registry.names()]
    if args.json:
        print(json.dumps(described, indent=1))
    else:
        print("\n\n".join(_text(leaf) for leaf in described))
    return EXIT_COMPLETED
