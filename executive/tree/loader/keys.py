"""Key wiring: every blackboard key a leaf reads is written by a leaf of the tree (or the runner), with one type."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from executive.schema.checker import Checker
from executive.schema.ports import KeyPort, Port, key_ports, type_key, type_name
from executive.schema.yaml_source import Loc
from executive.tree.loader.spec import NodeSpec
from executive.tree.registry import LeafRegistry
from executive.tree.runner_keys import KEYS, Key


def check_keys(root: NodeSpec, registry: LeafRegistry, checker: Checker, inputs: Mapping[str, Port] = {}) -> None:
    """Every key read is written by a leaf of the tree (or by the runner, or is one of the tree's ``inputs``,
    which the runner writes from the onboard API), and every writer and reader of a key agrees on the type of
    what it holds, as their key ports declare it (compared as :func:`type_key` texts: the ports index names
    a type without importing it)."""
    runner_keys = dict(KEYS) | {name: Key(name, port.type, port.doc) for name, port in inputs.items()}
    writers: dict[str, list[tuple[Any, str, Loc]]] = {}
    readers: list[tuple[str, str, KeyPort, Loc]] = []
    for node in root.walk():
        if not node.is_leaf:
            continue
        for port in key_ports(registry.ports(node.kind)):
            key = node.params.get(port.name, port.default)
            where = node.param_locs.get(port.name, node.loc)
            runner = runner_keys.get(key)
            if runner is not None and runner.fixed and key != port.default:
                checker.error(where, f"key {key!r} is the runner's; {node.kind}.{port.name} may not use it")
                continue
            if runner is not None and runner.type_key != type_key(port.of):
                checker.error(where, f"{node.kind}.{port.name} holds {type_name(port.of)}; key {key!r} is the "
                                     f"runner's {type_name(runner.type_key)}")
                continue
            if port.access in ("write", "update"):
                if runner is not None:
                    checker.error(where, f"key {key!r} is the runner's; {node.kind}.{port.name} may not write it")
                    continue
                writers.setdefault(key, []).append((port.of, f"{node.kind} at {node.loc}", where))
            if port.access in ("read", "update"):
                readers.append((key, node.kind, port, where))
    for key, by in writers.items():
        first_type, first, _ = by[0]
        for wtype, who, where in by[1:]:
            if type_key(wtype) != type_key(first_type):
                checker.error(where, f"{who} writes {key!r} as {type_name(wtype)}, but {first} writes "
                                     f"{type_name(first_type)}")
    for key, kind, port, where in readers:
        if key in runner_keys:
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
            if type_key(wtype) != type_key(port.of):
                checker.error(where, f"{kind}.{port.name} reads {key!r} as {type_name(port.of)}, but {who} writes "
                                     f"{type_name(wtype)}")
