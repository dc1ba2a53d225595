"""Key wiring: every blackboard key a leaf reads is written by a leaf of the tree (or the runner), with one type."""

from __future__ import annotations

from executive.schema.ports import KeyPort, key_ports
from executive.schema.yaml_source import Loc
from executive.tree.blackboard import KEYS
from executive.tree.loader.spec import Checker, NodeSpec
from executive.tree.registry import LeafRegistry


def check_keys(root: NodeSpec, registry: LeafRegistry, checker: Checker) -> None:
    """Every key read is written by a leaf of the tree (or by the runner), with one type."""
    writers: dict[str, list[tuple[str, str, Loc]]] = {}
    readers: list[tuple[str, str, str, KeyPort, Loc]] = []
    for node in root.walk():
        if not node.is_leaf:
            continue
        for port in key_ports(registry.ports(node.kind)):
            key = node.params.get(port.name, port.default)
            where = node.param_locs.get(port.name, node.loc)
            table = KEYS.get(port.default)
            ptype = table.type if table is not None else "?"
            target = KEYS.get(key)
            if target is not None and key != port.default and target.type != ptype:
                checker.error(where, f"{node.kind}.{port.name} is a {ptype}; key {key!r} holds {target.type}")
            if target is not None and target.fixed:
                checker.error(where, f"key {key!r} is the runner's; {node.kind}.{port.name} may not use it")
            if port.access in ("write", "update"):
                writers.setdefault(key, []).append((ptype, f"{node.kind} at {node.loc}", where))
            if port.access in ("read", "update"):
                readers.append((key, ptype, node.kind, port, where))
    for key, ptype, kind, port, where in readers:
        table = KEYS.get(key)
        if table is not None and table.runner_writes:
            continue
        written = writers.get(key)
        if not written and port.optional:
            continue
        if not written:
            others = ", ".join(f"{k} ({w[0][1]})" for k, w in writers.items()) or "none"
            checker.error(where, f"{kind} reads key {key!r} (port {port.name}), which nothing in this tree "
                                 f"writes; written here: {others}")
            continue
        for wtype, who, _ in written:
            if wtype != ptype:
                checker.error(where, f"{kind}.{port.name} reads {key!r} as {ptype}, but {who} writes {wtype}")
