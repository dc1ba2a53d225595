"""A tree as parsed from its files, before anything is built; and the checker that collects every problem."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.schema.ports import REQUIRED, Port
from executive.schema.yaml_source import Loc
from executive.tree.loader.node_kinds import NAME_PORT, NODE_KINDS
from executive.tree.registry import LeafRegistry


@dataclass
class NodeSpec:
    kind: str  # a NODE_KINDS key or a leaf name
    loc: Loc
    params: dict[str, Any]  # raw values (may be "$name" references) with their places
    param_locs: dict[str, Loc]
    children: list[NodeSpec] = field(default_factory=list)
    condition: NodeSpec | None = None
    source: str = ""  # the tree file it came from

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


@dataclass
class ParamDecl:
    """A tree parameter. ``type`` and ``default`` are what the tree file says or, where it says
    nothing, what the ports it feeds declare (``default_from`` names them)."""

    name: str
    type: type | None
    default: Any
    loc: Loc
    doc: str = ""
    default_from: str = ""  # "" when declared in the tree file

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass
class TreeSpec:
    path: Path
    root: NodeSpec
    parameters: dict[str, ParamDecl]
    description: str = ""
    inputs: dict[str, Port] = field(default_factory=dict)  # keys the onboard API sets (loader.inputs)


def is_ref(value: Any) -> bool:
    return isinstance(value, str) and value.startswith("$") and len(value) > 1


def ports_of(node: NodeSpec, registry: LeafRegistry) -> dict[str, Port]:
    if node.is_leaf:
        return {p.name: p for p in registry.ports(node.kind)} | {"name": NAME_PORT}
    return {p.name: p for p in NODE_KINDS[node.kind].keys}
