"""Building fresh py_trees behaviours from a validated tree, each node named as logs and diagrams show it."""

from __future__ import annotations

from typing import Any

from executive.schema.checker import Checker
from executive.schema.ports import PortError, bind
from executive.schema.yaml_source import Problems, SchemaError
from executive.tree.loader.node_kinds import NODE_KINDS, Behaviour
from executive.tree.loader.parameters import resolve
from executive.tree.loader.spec import NodeSpec, TreeSpec, copy_spec
from executive.tree.registry import LeafRegistry


def resolved(tree: TreeSpec, values: dict[str, Any], registry: LeafRegistry) -> NodeSpec:
    checker = Checker()
    root = copy_spec(tree.root)
    resolve(root, values, checker, registry)
    checker.raise_if_any()
    return root


def build_tree(tree: TreeSpec, values: dict[str, Any], registry: LeafRegistry) -> Behaviour:
    """Build fresh py_trees behaviours from a validated tree (parameters resolved)."""
    return _build(resolved(tree, values, registry), {}, registry)


def check_build(tree: TreeSpec, values: dict[str, Any], registry: LeafRegistry) -> None:
    """What :func:`build_tree` would refuse, found without building: each leaf's parameters bound to its ports as
    its constructor binds them (the first that fails, in build order, as the build says it). A leaf from the
    ports index (bt-exec's own) checks nothing else at construction, so its module is not imported; any other
    (a plugin's) is built, since its constructor may."""
    names: dict[str, int] = {}

    def visit(node: NodeSpec) -> None:
        label = _label(node, names, registry)
        if not node.is_leaf:
            for child in ([node.condition] if node.condition else []) + node.children:
                visit(child)
            return
        p = {k: v for k, v in node.params.items() if k != "name"}
        try:
            if registry.indexed(node.kind):
                bind(registry.ports(node.kind), p, node.kind)
            else:
                registry.build(node.kind, label, p)
        except PortError as exc:
            raise Problems([SchemaError(node.loc, f"{node.kind}: {exc}")]) from exc
    visit(resolved(tree, values, registry))


def _unique(name: str, names: dict[str, int]) -> str:
    n = names.get(name, 0) + 1
    names[name] = n
    return name if n == 1 else f"{name} ({n})"


def bind_leaf(node: NodeSpec, registry: LeafRegistry) -> dict[str, Any]:
    p = {k: v for k, v in node.params.items() if k != "name"}
    out = {port.name: port.default for port in registry.ports(node.kind) if not port.required}
    out.update(p)
    return out


def _label(node: NodeSpec, names: dict[str, int], registry: LeafRegistry) -> str:
    """The node's name in logs and diagrams: its ``name``, else its default, made unique in build order."""
    return _unique(node.params.get("name") or _default_name(node, registry), names)


def labelled(root: NodeSpec, registry: LeafRegistry) -> list[tuple[NodeSpec, str]]:
    """Every node with the name the built tree gives it (and the JSON-lines log uses), in build order."""
    names: dict[str, int] = {}
    out = []

    def visit(node: NodeSpec) -> None:
        out.append((node, _label(node, names, registry)))
        for child in ([node.condition] if node.condition else []) + node.children:
            visit(child)
    visit(root)
    return out


def _build(node: NodeSpec, names: dict[str, int], registry: LeafRegistry) -> Behaviour:
    label = _label(node, names, registry)
    p = dict(node.params)
    p.pop("name", None)
    if node.is_leaf:
        try:
            return registry.build(node.kind, label, p)
        except PortError as exc:
            raise Problems([SchemaError(node.loc, f"{node.kind}: {exc}")]) from exc
    kind = NODE_KINDS[node.kind]
    for port in kind.keys:
        p.setdefault(port.name, port.default)
    kids = [_build(c, names, registry) for c in ([node.condition] if node.condition else []) + node.children]
    return kind.build(label, p, kids)


def _default_name(node: NodeSpec, registry: LeafRegistry) -> str:
    if node.is_leaf:
        return node.kind
    if node.kind == "guard" and node.condition is not None and node.condition.is_leaf:
        # An emergency guard is named for its branch (``battery_low``): the name lives on the condition.
        branch = registry.branch(node.condition.kind)
        if branch is not None:
            return branch
    return node.kind.capitalize()
