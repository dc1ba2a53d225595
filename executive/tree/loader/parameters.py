"""Tree parameters: typed and defaulted from the ports they feed, substituted, checked against their ports."""

from __future__ import annotations

from typing import Any

from executive.schema.checker import Checker
from executive.schema.ports import REQUIRED, PortError
from executive.schema.yaml_source import Loc
from executive.tree.loader.spec import NodeSpec, ParamDecl, is_ref, ports_of
from executive.tree.registry import LeafRegistry


def infer_parameters(decls: dict[str, ParamDecl], root: NodeSpec, extra_uses: list[tuple[str, type | None, Any, str]],
           registry: LeafRegistry, checker: Checker) -> None:
    """Give every parameter the type and default of the ports it feeds, where the tree says none."""
    uses: dict[str, list[tuple[type | None, Any, str]]] = {name: [] for name in decls}
    for node in root.walk():
        ports = ports_of(node, registry)
        for key, value in node.params.items():
            if is_ref(value) and value[1:] in uses and key in ports:
                port = ports[key]
                default = REQUIRED if port.required else port.default
                uses[value[1:]].append((port.type, default, f"{node.kind}.{key} at {node.param_locs[key]}"))
    for name, ptype, default, where in extra_uses:
        if name in uses:
            uses[name].append((ptype, default, where))
    for name, decl in decls.items():
        found = uses[name]
        types = {t for t, _, _ in found if t is not None}
        if decl.type is None:
            if not found:
                checker.error(decl.loc, f"parameter {name!r} says no type and feeds no port to take one from")
                continue
            if len(types) > 1:
                listed = "; ".join(f"{t.__name__} ({w})" for t, _, w in found if t is not None)
                checker.error(decl.loc, f"parameter {name!r} feeds ports of different types: {listed}")
                continue
            decl.type = next(iter(types)) if types else None
        else:
            wrong = [(t, w) for t, _, w in found if t is not None and t is not decl.type
                     and not (t is float and decl.type is int)]
            for t, w in wrong:
                checker.error(decl.loc, f"parameter {name!r} is declared {decl.type.__name__} but feeds "
                                        f"{w}, which takes {t.__name__}")
        if decl.default is not REQUIRED or decl.default_from:
            continue
        if not found or any(d is REQUIRED for _, d, _ in found):
            continue  # required: some port it feeds has no default
        defaults = {repr(d): (d, w) for _, d, w in found}
        if len(defaults) > 1:
            listed = "; ".join(f"{w} defaults to {d!r}" for d, w in defaults.values())
            checker.error(decl.loc, f"parameter {name!r} has no default of its own and its ports disagree "
                                    f"({listed}): give it a default")
            continue
        decl.default, decl.default_from = next(iter(defaults.values()))


def substitute(node: NodeSpec, values: dict[str, Any], value_locs: dict[str, Loc]) -> None:
    """Replace ``$name`` by the value given for it (which may be a ``$name`` of the including tree)."""
    for n in node.walk():
        for key, raw in list(n.params.items()):
            if is_ref(raw) and raw[1:] in values:
                n.params[key] = values[raw[1:]]
                if raw[1:] in value_locs and is_ref(values[raw[1:]]):
                    n.param_locs[key] = value_locs[raw[1:]]


def check_refs(node: NodeSpec, params: dict[str, ParamDecl], checker: Checker) -> None:
    for n in node.walk():
        for key, value in n.params.items():
            if is_ref(value) and value[1:] not in params:
                declared = ", ".join(params) or "none"
                checker.error(n.param_locs[key], f"{value} is not a parameter of this tree (declared: {declared})")


def resolve(node: NodeSpec, values: dict[str, Any], checker: Checker, registry: LeafRegistry,
            value_locs: dict[str, Loc] | None = None) -> None:
    """Substitute ``$name`` references and check every value against its port."""
    value_locs = value_locs or {}
    for n in node.walk():
        ports = ports_of(n, registry)
        for key, raw in list(n.params.items()):
            value = raw
            origin = ""
            if is_ref(raw):
                ref = raw[1:]
                if ref not in values:
                    continue  # reported by check_refs / missing-parameter checks
                value = values[ref]
                origin = f" (from {raw}" + (f" at {value_locs[ref]}" if ref in value_locs else "") + ")"
            port = ports.get(key)
            if port is None:
                continue  # unknown key, already reported
            if value is None and not port.required and port.default is None:
                n.params[key] = None
                continue
            try:
                n.params[key] = port.check(value)
            except PortError as exc:
                checker.error(n.param_locs[key], f"{n.kind}: {exc}{origin}")
