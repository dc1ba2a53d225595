"""A tree as parsed from its files, before anything is built; and the checker that collects every problem."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from executive.schema.ports import REQUIRED, Port
from executive.schema.yaml_source import Loc
from executive.tree.loader.node_kinds import NAME_PORT, NODE_KINDS
from executive.tree.registry import LeafRegistry


class NodeSpec:
    """One node as parsed. (The loader's nodes are plain classes: a dataclass's methods are compiled at import by
    every command that reads a tree, and none is used.)"""

    __slots__ = ("children", "condition", "kind", "loc", "param_locs", "params", "source")

    def __init__(self, kind: str, loc: Loc, params: dict[str, Any], param_locs: dict[str, Loc],
                 children: list[NodeSpec] | None = None, condition: NodeSpec | None = None, source: str = "") -> None:
        self.kind = kind  # a NODE_KINDS key or a leaf name
        self.loc = loc
        self.params = params  # raw values (may be "$name" references) with their places
        self.param_locs = param_locs
        self.children = [] if children is None else children
        self.condition = condition
        self.source = source  # the tree file it came from

    def __repr__(self) -> str:
        return f"NodeSpec({self.kind!r} at {self.loc})"

    @property
    def is_leaf(self) -> bool:
        return self.kind not in NODE_KINDS

    def walk(self) -> Iterator[NodeSpec]:
        yield self
        if self.condition is not None:
            yield from self.condition.walk()
        for child in self.children:
            yield from child.walk()


def copy_spec(node: NodeSpec) -> NodeSpec:
    return NodeSpec(node.kind, node.loc, dict(node.params), dict(node.param_locs),
                    [copy_spec(c) for c in node.children],
                    copy_spec(node.condition) if node.condition is not None else None, node.source)


class ParamDecl:
    """A tree parameter. ``type`` and ``default`` are what the tree file says or, where it says
    nothing, what the ports it feeds declare (``default_from`` names them)."""

    __slots__ = ("default", "default_from", "doc", "loc", "name", "type")

    def __init__(self, name: str, type: type | None, default: Any, loc: Loc, doc: str = "",
                 default_from: str = "") -> None:
        self.name = name
        self.type = type
        self.default = default
        self.loc = loc
        self.doc = doc
        self.default_from = default_from  # "" when declared in the tree file

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


class TreeSpec:
    """A tree file as parsed: its root node, parameters, description and inputs."""

    __slots__ = ("description", "inputs", "parameters", "path", "root")

    def __init__(self, path: Path, root: NodeSpec, parameters: dict[str, ParamDecl], description: str = "",
                 inputs: dict[str, Port] | None = None) -> None:
        self.path = path
        self.root = root
        self.parameters = parameters
        self.description = description
        self.inputs = {} if inputs is None else inputs  # keys the onboard API sets (loader.inputs)


def is_ref(value: Any) -> bool:
    return isinstance(value, str) and value.startswith("$") and len(value) > 1


def ports_of(node: NodeSpec, registry: LeafRegistry) -> dict[str, Port]:
    if node.is_leaf:
        return {p.name: p for p in registry.ports(node.kind)} | {"name": NAME_PORT}
    return {p.name: p for p in NODE_KINDS[node.kind].keys}
