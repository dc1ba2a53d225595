"""Tree files parsed and checked: nodes, subtrees (with include cycles found), parameter declarations."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from executive.schema import yaml_source
from executive.schema.checker import Checker
from executive.schema.ports import REQUIRED, Port, PortError
from executive.schema.yaml_source import Loc, Located, Problems
from executive.tree.loader.inputs import INPUTS_EXPECTED, parse_inputs
from executive.tree.loader.keys import check_keys
from executive.tree.loader.node_kinds import NAME_PORT, NODE_KINDS
from executive.tree.loader.parameters import check_refs, infer_parameters, resolve, substitute
from executive.tree.loader.spec import NodeSpec, ParamDecl, TreeSpec, copy_spec, is_ref
from executive.tree.plugins import PluginError, register_named
from executive.tree.registry import LeafRegistry

PARAM_TYPES: dict[str, type] = {"float": float, "int": int, "bool": bool, "str": str, "list": list}


class ParseContext:
    """What parsing one tree file (and its subtrees) carries along."""

    __slots__ = ("checker", "extra_uses", "inputs", "registry", "stack")

    def __init__(self, registry: LeafRegistry, checker: Checker, stack: tuple[Path, ...],
                 inputs: dict[str, Port] | None = None) -> None:
        self.registry = registry
        self.checker = checker
        self.stack = stack
        # (parameter, type, default or where) for defaults a subtree declared itself
        self.extra_uses: list[tuple[str, type | None, Any, str]] = []
        self.inputs = {} if inputs is None else inputs  # every file's inputs:, the tree's and its subtrees'


def load_tree(path: Path | str, registry: LeafRegistry) -> TreeSpec:
    """A tree file, validated on its own (parameters at their defaults, keys wired)."""
    checker = Checker()
    tree = parse_tree_file(Path(path), ParseContext(registry, checker, ()), None)
    if tree is None:  # why is in the checker: parse_tree_file returns None only with an error said
        raise Problems(checker.errors)
    values = {n: d.default for n, d in tree.parameters.items() if not d.required}
    root = copy_spec(tree.root)
    resolve(root, values, checker, registry)
    if not checker.errors:
        check_keys(root, registry, checker, tree.inputs)
    checker.raise_if_any()
    return tree


LEAVES_EXPECTED = "a list of your own leaves' modules or .py files (relative to this file)"


def take_leaves(node: Located | None, path: Path, registry: LeafRegistry, checker: Checker) -> None:
    """A file's ``leaves:``: each module or ``.py`` file's leaves into the registry, before its nodes are read."""
    if node is None:
        return
    if not node.is_list:
        checker.error(node.loc, f"leaves must be {LEAVES_EXPECTED}")
        return
    for item in node.value:
        if not isinstance(item.value, str) or not item.value.strip():
            checker.error(item.loc, f"leaves: each entry must be a module name or a .py file, not {item.value!r}")
            continue
        try:
            register_named(registry, item.value.strip(), path)
        except PluginError as exc:
            checker.error(item.loc, str(exc))


def parse_tree_file(path: Path, ctx: ParseContext, include_loc: Loc | None) -> TreeSpec | None:
    checker = ctx.checker
    resolved_path = path.resolve()
    if resolved_path in ctx.stack:
        chain = " -> ".join(p.name for p in ctx.stack + (resolved_path,))
        checker.error(include_loc or Loc(str(path), 1, 1), f"include cycle: {chain}")
        return None
    try:
        doc = yaml_source.load(path)
    except Problems as exc:
        if include_loc is not None and exc.errors and exc.errors[0].message == "no such file":
            checker.error(include_loc, f"subtree file {path} does not exist")
        else:
            checker.errors.extend(exc.errors)
        return None
    if not checker.mapping(doc, f"tree file {path.name}",
                           {"root": "the root node", "parameters": "parameters the tree takes",
                            "description": "text", "leaves": LEAVES_EXPECTED, "inputs": INPUTS_EXPECTED},
                           required=("root",)):
        return None
    take_leaves(doc.value.get("leaves"), path, ctx.registry, checker)
    parse_inputs(doc.value.get("inputs"), checker, ctx.inputs)
    decls = _parse_param_decls(doc.value.get("parameters"), checker)
    sub = ParseContext(ctx.registry, checker, ctx.stack + (resolved_path,), inputs=ctx.inputs)
    root = _parse_node(doc.value["root"], path, sub)
    if root is None:
        return None
    check_refs(root, decls, checker)
    infer_parameters(decls, root, sub.extra_uses, ctx.registry, checker)
    desc = doc.value.get("description")
    return TreeSpec(path, root, decls, desc.value if desc else "", ctx.inputs)


def _parse_param_decls(node: Located | None, checker: Checker) -> dict[str, ParamDecl]:
    decls: dict[str, ParamDecl] = {}
    if node is None:
        return decls
    if not node.is_map:
        checker.error(node.loc, "parameters must be a mapping of name: type, or name: {type, default, doc}")
        return decls
    types = ", ".join(PARAM_TYPES)
    for name, entry in node.value.items():
        loc = node.key_locs[name]
        default = REQUIRED
        doc = ""
        tname: Any = None
        if entry.value is None:
            pass
        elif isinstance(entry.value, str):
            tname = entry.value
        elif entry.is_map:
            checker.mapping(entry, f"parameter {name!r}", {"type": types, "default": "a value", "doc": "text"})
            if "type" in entry.value:
                tname = entry.value["type"].value
            if "default" in entry.value:
                default = entry.value["default"].plain()
            if "doc" in entry.value:
                doc = str(entry.value["doc"].value)
        else:
            checker.error(entry.loc, f"parameter {name!r}: expected a type ({types}), {{type, default, doc}} "
                                     f"or nothing (type and default from the ports it feeds)")
            continue
        if tname is not None and tname not in PARAM_TYPES:
            checker.error(entry.loc, f"parameter {name!r}: unknown type {tname!r}; expected one of {types}")
            continue
        decl = ParamDecl(name, PARAM_TYPES[tname] if tname else None, default, loc, doc)
        if decl.type is not None and default is not REQUIRED and default is not None:
            try:
                decl.default = Port(name, decl.type).check(default)
            except PortError as exc:
                checker.error(entry.loc, f"default of {exc}")
                continue
        decls[name] = decl
    return decls


def _parse_node(node: Located, path: Path, ctx: ParseContext) -> NodeSpec | None:
    checker, registry = ctx.checker, ctx.registry
    kinds = ", ".join(list(NODE_KINDS) + ["subtree"])
    if isinstance(node.value, str):  # a bare leaf name: `- WaitStandby`
        kind, body = node.value, Located({}, node.loc)
        kind_loc = node.loc
    elif node.is_map and len(node.value) == 1:
        kind, body = next(iter(node.value.items()))
        kind_loc = node.key_locs[kind]
    else:
        checker.error(node.loc, f"expected a node: a mapping with one key, a node kind ({kinds}) "
                                f"or a leaf name")
        return None
    if kind == "subtree":
        return _parse_subtree(body, kind_loc, path, ctx)
    if body.value is None:
        body = Located({}, body.loc)
    if kind in NODE_KINDS:
        spec = NODE_KINDS[kind]
        allowed = {p.name: p.expected() for p in spec.keys}
        if spec.children == "children":
            allowed["children"] = "a list of nodes"
        elif spec.children == "child":
            allowed["child"] = "one node"
        for extra in spec.extra_nodes:
            allowed[extra] = "one node"
        required = [p.name for p in spec.keys if p.required] + \
                   ([spec.children] if spec.children else []) + list(spec.extra_nodes)
        if not checker.mapping(body, kind, allowed, required):
            return None
        out = NodeSpec(kind, kind_loc, {}, {}, source=str(path))
        for key, value in body.value.items():
            if key in ("children", "child", "condition") or key not in allowed:
                continue
            out.params[key] = value.value
            out.param_locs[key] = value.loc
        if spec.children == "children":
            kids = body.value["children"]
            if not kids.is_list or not kids.value:
                checker.error(kids.loc, f"{kind} children must be a non-empty list of nodes")
                return None
            parsed = [_parse_node(k, path, ctx) for k in kids.value]
            out.children = [c for c in parsed if c is not None]
        elif spec.children == "child":
            child = _parse_node(body.value["child"], path, ctx)
            out.children = [child] if child else []
        if "condition" in spec.extra_nodes:
            out.condition = _parse_node(body.value["condition"], path, ctx)
        return out
    if kind not in registry:
        skipped = registry.skipped(kind)
        checker.error(kind_loc, f"unknown node {kind!r}" + (f" ({skipped})" if skipped else "") +
                      f"; node kinds: {kinds}; leaves: {', '.join(registry.names())}")
        return None
    if not body.is_map:
        checker.error(body.loc, f"{kind} parameters must be a mapping of name: value")
        return None
    out = NodeSpec(kind, kind_loc, {}, {}, source=str(path))
    ports = {p.name: p for p in registry.ports(kind)} | {"name": NAME_PORT}
    for key, value in body.value.items():
        if key not in ports:
            checker.error(body.key_locs[key], f"{kind} has no parameter {key!r}; it takes: {', '.join(ports)}")
            continue
        if value.is_map:
            checker.error(value.loc, f"{kind} parameter {key!r} must be a plain value, not a mapping")
            continue
        out.params[key] = value.plain()
        out.param_locs[key] = value.loc
    for p in ports.values():
        if p.required and p.name not in body.value:
            checker.error(kind_loc, f"{kind} needs parameter {p.name!r} ({p.expected()})")
    return out


def _parse_subtree(body: Located, loc: Loc, path: Path, ctx: ParseContext) -> NodeSpec | None:
    """``subtree: FILE`` or ``{file, name, parameters}``: the subtree's parameters are given
    explicitly, as values or ``$name`` references to this tree's parameters (BT.CPP's
    SubTree remapping); those not given take the subtree's defaults."""
    checker = ctx.checker
    given: dict[str, Located] = {}
    given_locs: dict[str, Loc] = {}
    name = None
    if isinstance(body.value, str):
        file_value = body
    elif checker.mapping(body, "subtree", {"file": "a tree file, relative to this file", "name": "a name",
                                           "parameters": "values for the subtree's parameters"},
                         required=("file",)):
        file_value = body.value["file"]
        name_node = body.value.get("name")
        name = name_node.value if name_node else None
        params_node = body.value.get("parameters")
        if params_node is not None:
            if not params_node.is_map:
                checker.error(params_node.loc, "subtree parameters must be a mapping of name: value or $name")
            else:
                given, given_locs = dict(params_node.value), dict(params_node.key_locs)
    else:
        return None
    if not isinstance(file_value.value, str):
        checker.error(file_value.loc, "subtree file must be a path string")
        return None
    sub = parse_tree_file(path.parent / file_value.value, ctx, file_value.loc)
    if sub is None:
        return None
    values: dict[str, Any] = {}
    value_locs: dict[str, Loc] = {}
    for key, value in given.items():
        decl = sub.parameters.get(key)
        if decl is None:
            declared = ", ".join(sub.parameters) or "none"
            checker.error(given_locs[key], f"subtree {sub.path.name} has no parameter {key!r} (it takes: {declared})")
            continue
        raw = value.plain()
        if is_ref(raw):
            # A parameter of this tree; the subtree's own declared default is a use of it.
            if not decl.default_from and not decl.required:
                ctx.extra_uses.append((raw[1:], decl.type, decl.default,
                                       f"{sub.path.name} parameter {key} at {decl.loc}"))
        elif decl.type is not None and raw is not None:
            try:
                raw = Port(key, decl.type).check(raw)
            except PortError as exc:
                checker.error(value.loc, f"subtree {sub.path.name}: {exc}")
                continue
        values[key] = raw
        value_locs[key] = value.loc
    for key, decl in sub.parameters.items():
        if key in given:
            continue
        if decl.required:
            checker.error(loc, f"subtree {sub.path.name} needs parameter {key!r} (declared at {decl.loc})")
        else:
            values[key] = decl.default
    root = copy_spec(sub.root)
    substitute(root, values, value_locs)
    if name:
        root.params["name"] = name
        root.param_locs["name"] = loc
    return root
