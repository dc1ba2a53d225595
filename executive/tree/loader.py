"""Loading and validating missions and trees, then building py_trees trees.

Validation is complete before anything is built or connected: every problem
found is reported at once, each as ``file:line:col: message``.

A **tree file** has ``root`` (one node) and optional ``parameters`` (what the
tree takes from a mission or a parent tree) and ``description``. A parameter
that does not say its type or default takes them from the ports it feeds:
each default lives in one place, the leaf's port. A **mission file** has
``name``, ``tree`` (a tree file, relative to the mission), ``pois``, and
optional ``parameters``, ``connection``, ``tick_hz`` and ``description``.
See README for the full schema.

Leaves come from a :class:`~executive.tree.registry.LeafRegistry` the caller
gives; the other node kinds are the table :data:`NODE_KINDS`, each with its
own builder.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

import py_trees

from executive.mission.files import FORMATS, MissionDocument
from executive.mission.files.checks import Limits, check_document
from executive.mission.pois import USES, PoiSource, parse_inline
from executive.schema import yaml_source
from executive.schema.ports import KeyPort, Port, PortError, key_ports
from executive.schema.yaml_source import Loc, Located, Problems, SchemaError
from executive.tree.blackboard import KEYS
from executive.tree.registry import LeafRegistry

PARAM_TYPES: dict[str, type] = {"float": float, "int": int, "bool": bool, "str": str, "list": list}
Behaviour = py_trees.behaviour.Behaviour


# -- node kinds other than leaves ---------------------------------------------------
def _sequence(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    return py_trees.composites.Sequence(label, memory=p["memory"], children=kids)


def _selector(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    return py_trees.composites.Selector(label, memory=p["memory"], children=kids)


def _parallel(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    policy: py_trees.common.ParallelPolicy.Base = (
        py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=p["synchronise"]) if p["policy"] == "all"
        else py_trees.common.ParallelPolicy.SuccessOnOne())
    return py_trees.composites.Parallel(label, policy=policy, children=kids)


def _timeout(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Timeout(label, kids[0], duration=p["seconds"])


def _retry(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Retry(label, kids[0], num_failures=p["attempts"])


def _inverter(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    return py_trees.decorators.Inverter(label, kids[0])


def _oneshot(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    policy = (py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION if p["policy"] == "on_success"
              else py_trees.common.OneShotPolicy.ON_COMPLETION)
    return py_trees.decorators.OneShot(label, kids[0], policy=policy)


def _guard(label: str, p: dict[str, Any], kids: list[Behaviour]) -> Behaviour:
    # The sequence-without-memory form of an eternal guard (py_trees' own
    # recommendation): the condition (kids[0]) is ticked before the child on every tick.
    return py_trees.composites.Sequence(label, memory=False, children=kids)


@dataclass(frozen=True)
class NodeKind:
    keys: tuple[Port, ...]
    children: str | None  # "children" (list), "child" (one) or None
    build: Callable[[str, dict[str, Any], list[Behaviour]], Behaviour]
    extra_nodes: tuple[str, ...] = ()  # keys holding one node besides the child (guard's condition)
    doc: str = ""


_NAME = Port("name", str, None, "the node's name in logs and diagrams")
_MEMORY = "true: resume at the running child; false: start again from the first child every tick"
NODE_KINDS: dict[str, NodeKind] = {
    "sequence": NodeKind((_NAME, Port("memory", bool, doc=_MEMORY)), "children", _sequence,
                         doc="children in order until one fails"),
    "selector": NodeKind((_NAME, Port("memory", bool, doc="true: resume at the running child; "
                                      "false: re-check higher-priority children every tick")),
                         "children", _selector, doc="children in order until one succeeds"),
    "parallel": NodeKind((_NAME, Port("policy", str, "all", choices=("all", "one")),
                          Port("synchronise", bool, False)),
                         "children", _parallel, doc="all children every tick"),
    "timeout": NodeKind((_NAME, Port("seconds", float, minimum=0.0)), "child", _timeout,
                        doc="FAILURE when the child runs longer than seconds"),
    "retry": NodeKind((_NAME, Port("attempts", int, minimum=1)), "child", _retry,
                      doc="runs the child again after a failure, up to attempts times"),
    "inverter": NodeKind((_NAME,), "child", _inverter, doc="SUCCESS <-> FAILURE"),
    "oneshot": NodeKind((_NAME, Port("policy", str, "on_success", choices=("on_success", "on_completion"))),
                        "child", _oneshot,
                        doc="runs the child to success (or completion) once; then returns that result"),
    "guard": NodeKind((_NAME,), "child", _guard, extra_nodes=("condition",),
                      doc="runs the child while the condition succeeds, checked every tick"),
}


@dataclass
class NodeSpec:
    kind: str  # a NODE_KINDS key or a leaf name
    loc: Loc
    params: dict[str, Any]  # raw values (may be "$name" references) with their places
    param_locs: dict[str, Loc]
    children: list["NodeSpec"] = field(default_factory=list)
    condition: "NodeSpec | None" = None
    source: str = ""  # the tree file it came from

    @property
    def is_leaf(self) -> bool:
        return self.kind not in NODE_KINDS

    def walk(self) -> Iterator["NodeSpec"]:
        yield self
        if self.condition is not None:
            yield from self.condition.walk()
        for child in self.children:
            yield from child.walk()


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


NO_DEFAULT: Any = _Required()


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
        return self.default is NO_DEFAULT


@dataclass
class TreeSpec:
    path: Path
    root: NodeSpec
    parameters: dict[str, ParamDecl]
    description: str = ""


@dataclass
class ConnectionSettings:
    url: str | None = None
    baud: int = 115200
    source_system: int = 1
    source_component: int = 191  # MAV_COMP_ID_ONBOARD_COMPUTER
    target_system: int | None = None
    link_timeout_s: float = 3.0
    connect_timeout_s: float = 30.0


TICK_HZ_PORT = Port("tick_hz", float, 10.0, "tree ticks per second", minimum=0.1, maximum=1000)
_CONNECTION_DEFAULTS = ConnectionSettings()
CONNECTION_PORTS = (
    Port("url", str, None, "pymavlink connection string: /dev/ttyAMA0, udpin:0.0.0.0:14550, tcp:127.0.0.1:5760"),
    Port("baud", int, _CONNECTION_DEFAULTS.baud, "serial baud rate", minimum=1, maximum=12_000_000),
    Port("source_system", int, _CONNECTION_DEFAULTS.source_system, "our MAVLink system id", minimum=1,
         maximum=255),
    Port("source_component", int, _CONNECTION_DEFAULTS.source_component,
         "our component id (MAV_COMP_ID_ONBOARD_COMPUTER)", minimum=1, maximum=255),
    Port("target_system", int, None, "fly only this sysid (default: the first autopilot heard)", minimum=1,
         maximum=255),
    Port("link_timeout_s", float, _CONNECTION_DEFAULTS.link_timeout_s,
         "no autopilot HEARTBEAT for this long: link lost", minimum=0.5),
    Port("connect_timeout_s", float, _CONNECTION_DEFAULTS.connect_timeout_s,
         "give up (exit 3) if no autopilot is heard", minimum=0.1),
)


@dataclass
class Mission:
    path: Path
    name: str
    description: str
    tree: TreeSpec
    pois: PoiSource
    parameters: dict[str, Any]
    connection: ConnectionSettings
    tick_hz: float
    registry: LeafRegistry
    autopilot: str = "any"  # "ardupilot" | "px4" | "any": checked against the HEARTBEAT before anything is sent
    document: MissionDocument | None = None  # the PoI file as read and checked at load
    notes: tuple[str, ...] = ()  # what `check` tells about the PoI file (points merged, rows not used)
    on_stop: str = "continue"

    def build(self) -> Behaviour:
        return build_tree(self.tree, self.parameters, self.registry)

    def stop_action(self) -> Behaviour | None:
        """The leaf that carries out ``on_stop`` (None for ``continue``)."""
        kind = STOP_ACTIONS.get(self.on_stop)
        return self.registry[kind](name=f"on_stop {self.on_stop}") if kind else None

    def leaves(self) -> Iterator[tuple[str, dict[str, Any]]]:
        """(leaf name, parameters bound to its ports) of every leaf, as the tree resolves them."""
        root = resolved(self.tree, self.parameters, self.registry)
        for node in root.walk():
            if node.is_leaf:
                yield node.kind, _bind_leaf(node, self.registry)


# -- checking helpers ----------------------------------------------------------
class _Checker:
    def __init__(self) -> None:
        self.errors: list[SchemaError] = []

    def error(self, loc: Loc | str, message: str) -> None:
        self.errors.append(SchemaError(loc, message))

    def mapping(self, node: Located, what: str, allowed: dict[str, str], required: tuple[str, ...] | list[str] = (),
                ) -> bool:
        """Check ``node`` is a map; report unknown and missing keys. False if it is not a map or lacks a key."""
        if not node.is_map:
            self.error(node.loc, f"{what} must be a mapping with keys: {', '.join(allowed)}")
            return False
        for key, loc in node.key_locs.items():
            if key not in allowed:
                self.error(loc, f"unknown key {key!r} in {what}; expected one of: {', '.join(allowed)}")
        ok = True
        for key in required:
            if key not in node.value:
                self.error(node.loc, f"{what} needs key {key!r} ({allowed[key]})")
                ok = False
        return ok

    def raise_if_any(self) -> None:
        if self.errors:
            raise Problems(self.errors)


def _is_ref(value: Any) -> bool:
    return isinstance(value, str) and value.startswith("$") and len(value) > 1


@dataclass
class _Parse:
    """What parsing one tree file (and its subtrees) carries along."""

    registry: LeafRegistry
    checker: _Checker
    stack: tuple[Path, ...]
    # (parameter, type, default or NO_DEFAULT, where) for defaults a subtree declared itself
    extra_uses: list[tuple[str, type | None, Any, str]] = field(default_factory=list)


# -- trees -------------------------------------------------------------------------
def load_tree(path: Path | str, registry: LeafRegistry) -> TreeSpec:
    """A tree file, validated on its own (parameters at their defaults, keys wired)."""
    checker = _Checker()
    tree = _load_tree(Path(path), _Parse(registry, checker, ()), None)
    if tree is None:
        checker.raise_if_any()
        raise Problems(checker.errors)
    values = {n: d.default for n, d in tree.parameters.items() if not d.required}
    root = _copy(tree.root)
    resolve(root, values, checker, registry)
    if not checker.errors:
        _check_keys(root, registry, checker)
    checker.raise_if_any()
    return tree


def _load_tree(path: Path, ctx: _Parse, include_loc: Loc | None) -> TreeSpec | None:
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
                            "description": "text"}, required=("root",)):
        return None
    decls = _parse_param_decls(doc.value.get("parameters"), checker)
    sub = _Parse(ctx.registry, checker, ctx.stack + (resolved_path,))
    root = _parse_node(doc.value["root"], path, sub)
    if root is None:
        return None
    _check_refs(root, decls, checker)
    _infer(decls, root, sub.extra_uses, ctx.registry, checker)
    desc = doc.value.get("description")
    return TreeSpec(path, root, decls, desc.value if desc else "")


def _parse_param_decls(node: Located | None, checker: _Checker) -> dict[str, ParamDecl]:
    decls: dict[str, ParamDecl] = {}
    if node is None:
        return decls
    if not node.is_map:
        checker.error(node.loc, "parameters must be a mapping of name: type, or name: {type, default, doc}")
        return decls
    types = ", ".join(PARAM_TYPES)
    for name, entry in node.value.items():
        loc = node.key_locs[name]
        default = NO_DEFAULT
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
        if decl.type is not None and default is not NO_DEFAULT and default is not None:
            try:
                decl.default = Port(name, decl.type).check(default)
            except PortError as exc:
                checker.error(entry.loc, f"default of {exc}")
                continue
        decls[name] = decl
    return decls


def _ports_of(node: NodeSpec, registry: LeafRegistry) -> dict[str, Port]:
    if node.is_leaf:
        return {p.name: p for p in registry.ports(node.kind)} | {"name": _NAME}
    return {p.name: p for p in NODE_KINDS[node.kind].keys}


def _infer(decls: dict[str, ParamDecl], root: NodeSpec, extra_uses: list[tuple[str, type | None, Any, str]],
           registry: LeafRegistry, checker: _Checker) -> None:
    """Give every parameter the type and default of the ports it feeds, where the tree says none."""
    uses: dict[str, list[tuple[type | None, Any, str]]] = {name: [] for name in decls}
    for node in root.walk():
        ports = _ports_of(node, registry)
        for key, value in node.params.items():
            if _is_ref(value) and value[1:] in uses and key in ports:
                port = ports[key]
                default = NO_DEFAULT if port.required else port.default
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
        if decl.default is not NO_DEFAULT or decl.default_from:
            continue
        if not found or any(d is NO_DEFAULT for _, d, _ in found):
            continue  # required: some port it feeds has no default
        defaults = {repr(d): (d, w) for _, d, w in found}
        if len(defaults) > 1:
            listed = "; ".join(f"{w} defaults to {d!r}" for d, w in defaults.values())
            checker.error(decl.loc, f"parameter {name!r} has no default of its own and its ports disagree "
                                    f"({listed}): give it a default")
            continue
        decl.default, decl.default_from = next(iter(defaults.values()))


def _parse_node(node: Located, path: Path, ctx: _Parse) -> NodeSpec | None:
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
        checker.error(kind_loc, f"unknown node {kind!r}; node kinds: {kinds}; "
                                f"leaves: {', '.join(registry.names())}")
        return None
    if not body.is_map:
        checker.error(body.loc, f"{kind} parameters must be a mapping of name: value")
        return None
    out = NodeSpec(kind, kind_loc, {}, {}, source=str(path))
    ports = {p.name: p for p in registry.ports(kind)} | {"name": _NAME}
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


def _parse_subtree(body: Located, loc: Loc, path: Path, ctx: _Parse) -> NodeSpec | None:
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
    sub = _load_tree(path.parent / file_value.value, ctx, file_value.loc)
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
        if _is_ref(raw):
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
    root = _copy(sub.root)
    _substitute(root, values, value_locs)
    if name:
        root.params["name"] = name
        root.param_locs["name"] = loc
    return root


def _substitute(node: NodeSpec, values: dict[str, Any], value_locs: dict[str, Loc]) -> None:
    """Replace ``$name`` by the value given for it (which may be a ``$name`` of the including tree)."""
    for n in node.walk():
        for key, raw in list(n.params.items()):
            if _is_ref(raw) and raw[1:] in values:
                n.params[key] = values[raw[1:]]
                if raw[1:] in value_locs and _is_ref(values[raw[1:]]):
                    n.param_locs[key] = value_locs[raw[1:]]


def _check_refs(node: NodeSpec, params: dict[str, ParamDecl], checker: _Checker) -> None:
    for n in node.walk():
        for key, value in n.params.items():
            if _is_ref(value) and value[1:] not in params:
                declared = ", ".join(params) or "none"
                checker.error(n.param_locs[key], f"{value} is not a parameter of this tree (declared: {declared})")


# -- resolving parameters, checking keys, building -----------------------------------
def resolve(node: NodeSpec, values: dict[str, Any], checker: _Checker, registry: LeafRegistry,
            value_locs: dict[str, Loc] | None = None) -> None:
    """Substitute ``$name`` references and check every value against its port."""
    value_locs = value_locs or {}
    for n in node.walk():
        ports = _ports_of(n, registry)
        for key, raw in list(n.params.items()):
            value = raw
            origin = ""
            if _is_ref(raw):
                ref = raw[1:]
                if ref not in values:
                    continue  # reported by _check_refs / missing-parameter checks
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


def _check_keys(root: NodeSpec, registry: LeafRegistry, checker: _Checker) -> None:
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


def resolved(tree: TreeSpec, values: dict[str, Any], registry: LeafRegistry) -> NodeSpec:
    checker = _Checker()
    root = _copy(tree.root)
    resolve(root, values, checker, registry)
    checker.raise_if_any()
    return root


def build_tree(tree: TreeSpec, values: dict[str, Any], registry: LeafRegistry) -> Behaviour:
    """Build fresh py_trees behaviours from a validated tree (parameters resolved)."""
    return _build(resolved(tree, values, registry), {}, registry)


def _copy(node: NodeSpec) -> NodeSpec:
    return NodeSpec(node.kind, node.loc, dict(node.params), dict(node.param_locs),
                    [_copy(c) for c in node.children],
                    _copy(node.condition) if node.condition is not None else None, node.source)


def _unique(name: str, names: dict[str, int]) -> str:
    n = names.get(name, 0) + 1
    names[name] = n
    return name if n == 1 else f"{name} ({n})"


def _bind_leaf(node: NodeSpec, registry: LeafRegistry) -> dict[str, Any]:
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
        branch = getattr(registry[node.condition.kind], "branch", None)
        if branch is not None:
            return str(branch)
    return node.kind.capitalize()


# -- missions --------------------------------------------------------------------
MISSION_KEYS = {
    "name": "the mission's name",
    "description": "text",
    "tree": "a tree file, relative to this file",
    "pois": "{file: PATH, format: auto|float64|float32|csv|wpl|plan|geojson, use: pois|mission} "
            "or a list of [lat, lon] / {lat, lon, alt, hold_s, name, photo}",
    "parameters": "values for the tree's parameters",
    "connection": "{url, baud, source_system, source_component, target_system, link_timeout_s, connect_timeout_s}",
    "tick_hz": "ticks per second (default 10)",
    "autopilot": "ardupilot | px4 | any (default any): the autopilot this mission is for",
    "on_stop": "continue | rtl | land (default continue): what SIGINT/SIGTERM does to a flying vehicle",
}
AUTOPILOT_PORT = Port("autopilot", str, "any", "the autopilot this mission is for", choices=("ardupilot", "px4", "any"))
ON_STOP_PORT = Port("on_stop", str, "continue", "what stopping bt-exec does to a flying vehicle",
                    choices=("continue", "rtl", "land"))
# The leaf each on_stop commands with (the registry's emergency mode actions).
STOP_ACTIONS = {"rtl": "ReturnToLaunch", "land": "LandNow"}


def _top_level(v: dict[str, Located], port: Port, checker: _Checker) -> Any:
    """A mission's top-level setting held to its port: its value, or the default with the error noted."""
    if port.name not in v:
        return port.default
    try:
        return port.check(v[port.name].value)
    except PortError as exc:
        checker.error(v[port.name].loc, str(exc))
        return port.default


def load_mission(path: Path | str, registry: LeafRegistry) -> Mission:
    path = Path(path)
    checker = _Checker()
    doc = yaml_source.load(path)
    if doc.is_map and "root" in doc.value and "tree" not in doc.value:
        checker.error(doc.loc, f"{path.name} is a tree file (it has 'root'); a mission needs 'tree', 'name' and 'pois'")
        checker.raise_if_any()
    # Unknown keys are reported with everything else; only a missing required key stops here.
    if not checker.mapping(doc, f"mission {path.name}", MISSION_KEYS, required=("name", "tree", "pois")):
        checker.raise_if_any()
    v = doc.value
    name = v["name"].value
    if not isinstance(name, str) or not name.strip():
        checker.error(v["name"].loc, "name must be a non-empty string")
    tree = None
    tree_node = v["tree"]
    if not isinstance(tree_node.value, str):
        checker.error(tree_node.loc, "tree must be the path of a tree file")
    else:
        tree_path = path.parent / tree_node.value
        if not tree_path.exists():
            checker.error(tree_node.loc, f"tree file {tree_node.value} does not exist (looked for {tree_path})")
        else:
            tree = _load_tree(tree_path, _Parse(registry, checker, ()), None)
    pois = _parse_pois(v["pois"], path, checker)
    connection = _parse_connection(v.get("connection"), checker)
    tick_hz, autopilot, on_stop = (_top_level(v, port, checker) for port in (TICK_HZ_PORT, AUTOPILOT_PORT,
                                                                               ON_STOP_PORT))
    values: dict[str, Any] = {}
    if tree is not None:
        values = _bind_parameters(tree, v.get("parameters"), doc, checker, registry)
    checker.raise_if_any()
    assert tree is not None and pois is not None
    desc = v.get("description")
    mission = Mission(path, name, desc.value if desc else "", tree, pois, values, connection, tick_hz, registry,
                      autopilot, on_stop=on_stop)
    document = _load_document(pois, v["pois"], checker)
    if document is not None:
        errors, notes = check_document(document, pois.use, _limits(mission))
        checker.errors.extend(errors)
        mission.document, mission.notes = document, tuple(notes)
    checker.raise_if_any()
    # Build once now, so that every leaf's own checks run before anything connects.
    mission.build()
    return mission


def _bind_parameters(tree: TreeSpec, node: Located | None, doc: Located, checker: _Checker,
                     registry: LeafRegistry) -> dict[str, Any]:
    values: dict[str, Any] = {}
    locs: dict[str, Loc] = {}
    given: dict[str, Located] = {}
    if node is not None:
        if not node.is_map:
            checker.error(node.loc, "parameters must be a mapping of name: value")
        else:
            given = node.value
    for key, value in given.items():
        decl = tree.parameters.get(key)
        assert node is not None
        loc = node.key_locs[key]
        if decl is None:
            declared = ", ".join(tree.parameters) or "none"
            checker.error(loc, f"parameter {key!r} is not declared by tree {tree.path.name} (it takes: {declared})")
            continue
        if decl.type is None:
            continue  # its declaration is already reported
        try:
            values[key] = Port(key, decl.type).check(value.plain())
            locs[key] = value.loc
        except PortError as exc:
            checker.error(value.loc, str(exc))
    for name, decl in tree.parameters.items():
        if name in values or name in given:
            continue
        if decl.required:
            where = node.loc if node is not None else doc.loc
            type_name = decl.type.__name__ if decl.type else "?"
            checker.error(where, f"missing parameter {name!r} ({type_name}) for tree "
                                 f"{tree.path.name} (declared at {decl.loc})")
        else:
            values[name] = decl.default
    if not checker.errors:
        root = _copy(tree.root)
        resolve(root, values, checker, registry, locs)
        if not checker.errors:
            _check_keys(root, registry, checker)
    return values


POIS_KEYS = {"file": "a PoI or mission file, relative to the mission",
             "format": " | ".join(FORMATS),
             "use": "pois (take the file's waypoints as PoIs) | mission (upload the file's own items)"}


def _parse_pois(node: Located, mission_path: Path, checker: _Checker) -> PoiSource | None:
    if node.is_list:
        pois, errors = parse_inline(node)
        checker.errors.extend(errors)
        return PoiSource(inline=tuple(pois))
    if not checker.mapping(node, "pois", POIS_KEYS, required=("file",)):
        return None
    values = {}
    for key, port in (("format", Port("format", str, "auto", choices=tuple(FORMATS))),
                      ("use", Port("use", str, "pois", choices=USES))):
        try:
            values[key] = port.check(node.value[key].value) if key in node.value else port.default
        except PortError as exc:
            checker.error(node.value[key].loc, f"pois {exc}")
            return None
    file_node = node.value["file"]
    if not isinstance(file_node.value, str):
        checker.error(file_node.loc, "pois file must be a path string")
        return None
    path = mission_path.parent / file_node.value
    source = PoiSource(path=path, format=values["format"], use=values["use"])
    if not path.exists():
        checker.error(file_node.loc, f"PoI file {file_node.value} does not exist (looked for {source.path})")
    return source


def _load_document(source: PoiSource, node: Located, checker: _Checker) -> MissionDocument | None:
    """The PoI source read now, so that ``check`` finds what a flight would."""
    if source.path is not None and not source.path.exists():
        return None
    try:
        return source.load()
    except Problems as exc:
        at = node.value["file"].loc if node.is_map and "file" in node.value else node.loc
        checker.errors.extend(SchemaError(e.loc, f"{e.message} (pois at {at})") for e in exc.errors)
        return None


def _limits(mission: "Mission") -> Limits:
    """The mission's altitude and geofence, from the ports of its leaves that take them."""
    def smallest(name: str) -> float | None:  # 0 is "off" for the geofence's ports
        values = [p[name] for _, p in mission.leaves() if isinstance(p.get(name), (int, float)) and p[name] > 0]
        return min(values) if values else None
    return Limits(smallest("altitude_m"), smallest("max_altitude_m"), smallest("max_distance_m"))


def _parse_connection(node: Located | None, checker: _Checker) -> ConnectionSettings:
    settings = ConnectionSettings()
    if node is None:
        return settings
    ports = {p.name: p for p in CONNECTION_PORTS}
    if not checker.mapping(node, "connection", {p.name: p.expected() for p in CONNECTION_PORTS}):
        return settings
    for key, value in node.value.items():
        if key not in ports or (value.value is None and ports[key].default is None):
            continue
        try:
            setattr(settings, key, ports[key].check(value.value))
        except PortError as exc:
            checker.error(value.loc, str(exc))
    return settings


def load_any(path: Path | str, registry: LeafRegistry) -> Mission | TreeSpec:
    """A mission or a tree file, told apart by their keys (``tree`` vs ``root``)."""
    path = Path(path)
    doc = yaml_source.load(path)
    if doc.is_map and "root" in doc.value and "tree" not in doc.value:
        return load_tree(path, registry)
    return load_mission(path, registry)
