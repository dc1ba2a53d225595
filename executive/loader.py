"""Loading and validating missions and trees, then building py_trees trees.

Validation is complete before anything is built or connected: every problem
found is reported at once, each as ``file:line:col: message``.

A **tree file** has ``root`` (one node) and optional ``parameters`` (what the
tree needs from a mission, with types and defaults) and ``description``.
A **mission file** has ``name``, ``tree`` (a tree file, relative to the
mission), ``pois``, and optional ``parameters``, ``connection``, ``tick_hz``
and ``description``. See README for the full schema.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import py_trees

from executive import yaml_source
from executive.pois import POI_FORMATS, PoiSource, parse_inline
from executive.ports import Port, PortError
from executive.yaml_source import Located, Loc, Problems, SchemaError

PARAM_TYPES = {"float": float, "int": int, "bool": bool, "str": str, "list": list}


def _registry() -> dict[str, type]:
    from behaviours import REGISTRY
    return REGISTRY


# -- node kinds other than leaves ---------------------------------------------------
@dataclass(frozen=True)
class NodeKind:
    keys: tuple[Port, ...]
    children: str | None  # "children" (list), "child" (one) or None
    extra_nodes: tuple[str, ...] = ()  # keys holding one node besides the child (guard's condition)
    doc: str = ""


_NAME = Port("name", str, None, "the node's name in logs and diagrams")
NODE_KINDS = {
    "sequence": NodeKind((_NAME, Port("memory", bool, doc="true: resume at the running child; "
                                      "false: start again from the first child every tick")),
                         "children", doc="children in order until one fails"),
    "selector": NodeKind((_NAME, Port("memory", bool, doc="true: resume at the running child; "
                                      "false: re-check higher-priority children every tick")),
                         "children", doc="children in order until one succeeds"),
    "parallel": NodeKind((_NAME, Port("policy", str, "all", choices=("all", "one")),
                          Port("synchronise", bool, False)),
                         "children", doc="all children every tick"),
    "timeout": NodeKind((_NAME, Port("seconds", float, minimum=0.0)), "child",
                        doc="FAILURE when the child runs longer than seconds"),
    "retry": NodeKind((_NAME, Port("attempts", int, minimum=1)), "child",
                      doc="runs the child again after a failure, up to attempts times"),
    "inverter": NodeKind((_NAME,), "child", doc="SUCCESS <-> FAILURE"),
    "oneshot": NodeKind((_NAME, Port("policy", str, "on_success", choices=("on_success", "on_completion"))),
                        "child",
                        doc="runs the child to success (or completion) once; then returns that result"),
    "guard": NodeKind((_NAME,), "child", extra_nodes=("condition",),
                      doc="runs the child while the condition succeeds, checked every tick"),
}


@dataclass
class NodeSpec:
    kind: str  # a NODE_KINDS key or a leaf class name
    loc: Loc
    params: dict[str, Any]  # raw values (may be "$name" references) with their places
    param_locs: dict[str, Loc]
    children: list["NodeSpec"] = field(default_factory=list)
    condition: "NodeSpec | None" = None
    source: str = ""  # the tree file it came from

    @property
    def is_leaf(self) -> bool:
        return self.kind not in NODE_KINDS


@dataclass(frozen=True)
class ParamDecl:
    name: str
    type: type
    default: Any
    loc: Loc
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is _NO_DEFAULT


_NO_DEFAULT = object()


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


CONNECTION_PORTS = (
    Port("url", str, None, "pymavlink connection string: /dev/ttyAMA0, udpin:0.0.0.0:14550, tcp:127.0.0.1:5760"),
    Port("baud", int, 115200, "serial baud rate", minimum=1),
    Port("source_system", int, 1, "our MAVLink system id", minimum=1, maximum=255),
    Port("source_component", int, 191, "our component id (MAV_COMP_ID_ONBOARD_COMPUTER)", minimum=1, maximum=255),
    Port("target_system", int, None, "fly only this sysid (default: the first autopilot heard)", minimum=1, maximum=255),
    Port("link_timeout_s", float, 3.0, "no autopilot HEARTBEAT for this long: link lost", minimum=0.5),
    Port("connect_timeout_s", float, 30.0, "give up (exit 3) if no autopilot is heard", minimum=0.1),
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

    def build(self) -> py_trees.behaviour.Behaviour:
        return build_tree(self.tree, self.parameters)


# -- checking helpers ----------------------------------------------------------
class _Checker:
    def __init__(self):
        self.errors: list[SchemaError] = []

    def error(self, loc, message: str) -> None:
        self.errors.append(SchemaError(loc, message))

    def mapping(self, node: Located, what: str, allowed: dict[str, str], required=()) -> bool:
        """Check ``node`` is a map with only ``allowed`` keys; report what is wrong."""
        if not node.is_map:
            self.error(node.loc, f"{what} must be a mapping with keys: {', '.join(allowed)}")
            return False
        ok = True
        for key, loc in node.key_locs.items():
            if key not in allowed:
                self.error(loc, f"unknown key {key!r} in {what}; expected one of: {', '.join(allowed)}")
                ok = False
        for key in required:
            if key not in node.value:
                self.error(node.loc, f"{what} needs key {key!r} ({allowed[key]})")
                ok = False
        return ok

    def raise_if_any(self) -> None:
        if self.errors:
            raise Problems(self.errors)


def _is_ref(value) -> bool:
    return isinstance(value, str) and value.startswith("$") and len(value) > 1


# -- trees -------------------------------------------------------------------------
def load_tree(path: Path | str, _stack: tuple[Path, ...] = (), _checker: _Checker | None = None,
              _include_loc: Loc | None = None) -> TreeSpec:
    path = Path(path)
    resolved = path.resolve()
    checker = _checker or _Checker()
    if resolved in _stack:
        chain = " -> ".join(p.name for p in _stack + (resolved,))
        checker.error(_include_loc or Loc(str(path), 1, 1), f"include cycle: {chain}")
        raise Problems(checker.errors)
    try:
        doc = yaml_source.load(path)
    except Problems as exc:
        if _include_loc is not None and exc.errors and exc.errors[0].message == "no such file":
            checker.error(_include_loc, f"subtree file {path} does not exist")
        else:
            checker.errors.extend(exc.errors)
        raise Problems(checker.errors)
    if not checker.mapping(doc, f"tree file {path.name}",
                           {"root": "the root node", "parameters": "parameters the tree takes",
                            "description": "text"}, required=("root",)):
        raise Problems(checker.errors)
    params = _parse_param_decls(doc.value.get("parameters"), checker)
    stack = _stack + (resolved,)
    root = _parse_node(doc.value["root"], path, stack, checker, params)
    desc = doc.value.get("description")
    if _checker is None:
        _check_refs(root, params, checker)
        defaults = {n: d.default for n, d in params.items() if not d.required}
        resolve(_copy(root), defaults, checker)
        checker.raise_if_any()
    return TreeSpec(path, root, params, desc.value if desc else "")


def _parse_param_decls(node: Located | None, checker: _Checker) -> dict[str, ParamDecl]:
    decls: dict[str, ParamDecl] = {}
    if node is None:
        return decls
    if not node.is_map:
        checker.error(node.loc, "parameters must be a mapping of name: type or name: {type, default, doc}")
        return decls
    types = ", ".join(PARAM_TYPES)
    for name, entry in node.value.items():
        loc = node.key_locs[name]
        default = _NO_DEFAULT
        doc = ""
        if isinstance(entry.value, str):
            tname = entry.value
        elif entry.is_map:
            if not checker.mapping(entry, f"parameter {name!r}", {"type": types, "default": "a value",
                                                                 "doc": "text"}, required=("type",)):
                continue
            tname = entry.value["type"].value
            if "default" in entry.value:
                default = entry.value["default"].value
            if "doc" in entry.value:
                doc = str(entry.value["doc"].value)
        else:
            checker.error(entry.loc, f"parameter {name!r}: expected a type ({types}) or {{type, default, doc}}")
            continue
        if tname not in PARAM_TYPES:
            checker.error(entry.loc, f"parameter {name!r}: unknown type {tname!r}; expected one of {types}")
            continue
        decl = ParamDecl(name, PARAM_TYPES[tname], default, loc, doc)
        if default is not _NO_DEFAULT and default is not None:
            try:
                Port(name, decl.type).check(default)
            except PortError as exc:
                checker.error(entry.loc, f"default of {exc}")
                continue
        decls[name] = decl
    return decls


def _merge_decls(into: dict[str, ParamDecl], more: dict[str, ParamDecl], checker: _Checker) -> None:
    for name, decl in more.items():
        have = into.get(name)
        if have is None:
            into[name] = decl
        elif have.type is not decl.type:
            checker.error(decl.loc, f"parameter {name!r} is declared {decl.type.__name__} here "
                                    f"but {have.type.__name__} at {have.loc}")


def _parse_node(node: Located, path: Path, stack, checker: _Checker, params) -> NodeSpec | None:
    registry = _registry()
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
        return _parse_subtree(body, kind_loc, path, stack, checker, params)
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
            if key in ("children", "child", "condition"):
                continue
            out.params[key] = value.value
            out.param_locs[key] = value.loc
        if spec.children == "children":
            kids = body.value["children"]
            if not kids.is_list or not kids.value:
                checker.error(kids.loc, f"{kind} children must be a non-empty list of nodes")
                return None
            out.children = [c for c in (_parse_node(k, path, stack, checker, params) for k in kids.value) if c]
        elif spec.children == "child":
            child = _parse_node(body.value["child"], path, stack, checker, params)
            out.children = [child] if child else []
        if "condition" in spec.extra_nodes:
            out.condition = _parse_node(body.value["condition"], path, stack, checker, params)
        return out
    if kind not in registry:
        checker.error(kind_loc, f"unknown node {kind!r}; node kinds: {kinds}; "
                                f"leaves: {', '.join(sorted(registry))}")
        return None
    if not body.is_map:
        checker.error(body.loc, f"{kind} parameters must be a mapping of name: value")
        return None
    out = NodeSpec(kind, kind_loc, {}, {}, source=str(path))
    for key, value in body.value.items():
        if value.is_map:
            checker.error(value.loc, f"{kind} parameter {key!r} must be a plain value, not a mapping")
            continue
        out.params[key] = value.plain()
        out.param_locs[key] = value.loc
    ports = {p.name: p for p in registry[kind].ports} | {"name": _NAME}
    for key in out.params:
        if key not in ports:
            checker.error(body.key_locs[key], f"{kind} has no parameter {key!r}; it takes: "
                                              f"{', '.join(ports)}")
    for p in ports.values():
        if p.required and p.name not in out.params:
            checker.error(kind_loc, f"{kind} needs parameter {p.name!r} ({p.expected()})")
    return out


def _parse_subtree(body: Located, loc: Loc, path: Path, stack, checker: _Checker, params):
    if isinstance(body.value, str):
        file_value, name = body, None
    elif checker.mapping(body, "subtree", {"file": "a tree file, relative to this file",
                                           "name": "a name"}, required=("file",)):
        file_value = body.value["file"]
        name = body.value.get("name")
        name = name.value if name else None
    else:
        return None
    if not isinstance(file_value.value, str):
        checker.error(file_value.loc, "subtree file must be a path string")
        return None
    target = path.parent / file_value.value
    try:
        sub = load_tree(target, stack, checker, file_value.loc)
    except Problems:
        return None
    _merge_decls(params, sub.parameters, checker)
    root = sub.root
    if name and root is not None:
        root.params["name"] = name
        root.param_locs["name"] = loc
    return root


def _check_refs(node: NodeSpec | None, params: dict[str, ParamDecl], checker: _Checker) -> None:
    if node is None:
        return
    for key, value in node.params.items():
        if _is_ref(value) and value[1:] not in params:
            declared = ", ".join(params) or "none"
            checker.error(node.param_locs[key], f"{value} is not a parameter of this tree "
                                                f"(declared: {declared})")
    for child in node.children:
        _check_refs(child, params, checker)
    _check_refs(node.condition, params, checker)


# -- resolving parameters and building ------------------------------------------
def _port_for(node: NodeSpec, key: str) -> Port:
    if node.is_leaf:
        if key == "name":
            return _NAME
        return {p.name: p for p in _registry()[node.kind].ports}[key]
    return {p.name: p for p in NODE_KINDS[node.kind].keys}[key]


def resolve(node: NodeSpec | None, values: dict[str, Any], checker: _Checker,
            value_locs: dict[str, Loc] | None = None) -> None:
    """Substitute ``$name`` references and check every value against its port."""
    if node is None:
        return
    value_locs = value_locs or {}
    for key, raw in list(node.params.items()):
        value = raw
        origin = ""
        if _is_ref(raw):
            ref = raw[1:]
            if ref not in values:
                continue  # reported by _check_refs / missing-parameter checks
            value = values[ref]
            origin = f" (from {raw}" + (f" at {value_locs[ref]}" if ref in value_locs else "") + ")"
        try:
            port = _port_for(node, key)
        except KeyError:
            continue  # unknown key, already reported
        if value is None and not port.required and port.default is None:
            node.params[key] = None
            continue
        try:
            node.params[key] = port.check(value)
        except PortError as exc:
            checker.error(node.param_locs[key], f"{node.kind}: {exc}{origin}")
    for child in node.children:
        resolve(child, values, checker, value_locs)
    resolve(node.condition, values, checker, value_locs)


def build_tree(tree: TreeSpec, values: dict[str, Any]) -> py_trees.behaviour.Behaviour:
    """Build fresh py_trees behaviours from a validated tree (parameters resolved)."""
    checker = _Checker()
    root = _copy(tree.root)
    resolve(root, values, checker)
    checker.raise_if_any()
    names: dict[str, int] = {}
    return _build(root, names)


def _copy(node: NodeSpec | None) -> NodeSpec | None:
    if node is None:
        return None
    return NodeSpec(node.kind, node.loc, dict(node.params), dict(node.param_locs),
                    [_copy(c) for c in node.children], _copy(node.condition), node.source)


def _unique(name: str, names: dict[str, int]) -> str:
    n = names.get(name, 0) + 1
    names[name] = n
    return name if n == 1 else f"{name} ({n})"


def _build(node: NodeSpec, names: dict[str, int]) -> py_trees.behaviour.Behaviour:
    p = dict(node.params)
    label = _unique(p.pop("name", None) or _default_name(node), names)
    if node.is_leaf:
        cls = _registry()[node.kind]
        try:
            behaviour = cls(name=label, **p)
        except PortError as exc:
            raise Problems([SchemaError(node.loc, f"{node.kind}: {exc}")])
        behaviour.spec_loc = node.loc
        return behaviour
    kids = [_build(c, names) for c in node.children]
    kind = node.kind
    for port in NODE_KINDS[kind].keys:
        p.setdefault(port.name, port.default)
    c = py_trees.composites
    d = py_trees.decorators
    if kind == "sequence":
        b = c.Sequence(label, memory=p["memory"], children=kids)
    elif kind == "selector":
        b = c.Selector(label, memory=p["memory"], children=kids)
    elif kind == "parallel":
        policy = (py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=p["synchronise"])
                  if p["policy"] == "all" else
                  py_trees.common.ParallelPolicy.SuccessOnOne())
        b = c.Parallel(label, policy=policy, children=kids)
    elif kind == "timeout":
        b = d.Timeout(label, kids[0], duration=p["seconds"])
    elif kind == "retry":
        b = d.Retry(label, kids[0], num_failures=p["attempts"])
    elif kind == "inverter":
        b = d.Inverter(label, kids[0])
    elif kind == "oneshot":
        policy = (py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION if p["policy"] == "on_success"
                  else py_trees.common.OneShotPolicy.ON_COMPLETION)
        b = d.OneShot(label, kids[0], policy=policy)
    elif kind == "guard":
        # The sequence-without-memory form of an eternal guard (py_trees' own
        # recommendation): the condition is ticked before the child on every tick.
        condition = _build(node.condition, names)
        b = c.Sequence(label, memory=False, children=[condition] + kids)
    else:  # pragma: no cover - NODE_KINDS and this switch are kept in step
        raise AssertionError(kind)
    b.spec_kind = kind
    b.spec_loc = node.loc
    return b


def _default_name(node: NodeSpec) -> str:
    return node.kind if node.is_leaf else node.kind.capitalize()


# -- missions --------------------------------------------------------------------
MISSION_KEYS = {
    "name": "the mission's name",
    "description": "text",
    "tree": "a tree file, relative to this file",
    "pois": "{file: PATH, format: float64|float32} or a list of [lat, lon]",
    "parameters": "values for the tree's parameters",
    "connection": "{url, baud, source_system, source_component, target_system, link_timeout_s, connect_timeout_s}",
    "tick_hz": "ticks per second (default 10)",
}


def load_mission(path: Path | str) -> Mission:
    path = Path(path)
    checker = _Checker()
    doc = yaml_source.load(path)
    if "root" in (doc.value if doc.is_map else {}) and "tree" not in doc.value:
        checker.error(doc.loc, f"{path.name} is a tree file (it has 'root'); a mission needs 'tree', 'name' and 'pois'")
        checker.raise_if_any()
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
            try:
                tree = load_tree(tree_path)
            except Problems as exc:
                checker.errors.extend(exc.errors)
    pois = _parse_pois(v["pois"], path, checker)
    connection = _parse_connection(v.get("connection"), checker)
    tick_hz = 10.0
    if "tick_hz" in v:
        try:
            tick_hz = Port("tick_hz", float, minimum=0.1, maximum=1000).check(v["tick_hz"].value)
        except PortError as exc:
            checker.error(v["tick_hz"].loc, str(exc))
    values: dict[str, Any] = {}
    if tree is not None:
        values = _bind_parameters(tree, v.get("parameters"), doc, checker)
    checker.raise_if_any()
    desc = v.get("description")
    mission = Mission(path, name, desc.value if desc else "", tree, pois, values, connection, tick_hz)
    # Build once now, so that every leaf's own checks run before anything connects.
    mission.build()
    return mission


def _bind_parameters(tree: TreeSpec, node: Located | None, doc: Located, checker: _Checker) -> dict:
    values: dict[str, Any] = {}
    locs: dict[str, Loc] = {}
    given = {}
    if node is not None:
        if not node.is_map:
            checker.error(node.loc, "parameters must be a mapping of name: value")
        else:
            given = node.value
    for key, value in given.items():
        decl = tree.parameters.get(key)
        loc = node.key_locs[key]
        if decl is None:
            declared = ", ".join(tree.parameters) or "none"
            checker.error(loc, f"parameter {key!r} is not declared by tree {tree.path.name} (it takes: {declared})")
            continue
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
            checker.error(where, f"missing parameter {name!r} ({decl.type.__name__}) for tree "
                                 f"{tree.path.name} (declared at {decl.loc})")
        else:
            values[name] = decl.default
    if not checker.errors:
        root = _copy(tree.root)
        resolve(root, values, checker, locs)
    return values


def _parse_pois(node: Located, mission_path: Path, checker: _Checker) -> PoiSource | None:
    if node.is_list:
        pois, errors = parse_inline(node)
        checker.errors.extend(errors)
        return PoiSource(inline=tuple(pois))
    if not checker.mapping(node, "pois", {"file": "a PoI file, relative to the mission",
                                          "format": " | ".join(POI_FORMATS)}, required=("file",)):
        return None
    fmt_node = node.value.get("format")
    fmt = fmt_node.value if fmt_node else "float64"
    if fmt not in POI_FORMATS:
        checker.error(fmt_node.loc, f"pois format must be one of {', '.join(POI_FORMATS)}, not {fmt!r}")
        return None
    file_node = node.value["file"]
    if not isinstance(file_node.value, str):
        checker.error(file_node.loc, "pois file must be a path string")
        return None
    source = PoiSource(path=mission_path.parent / file_node.value, format=fmt)
    if not source.path.exists():
        checker.error(file_node.loc, f"PoI file {file_node.value} does not exist (looked for {source.path})")
        return source
    try:
        source.read()
    except Problems as exc:
        checker.errors.extend(SchemaError(e.loc, f"{e.message} (pois at {file_node.loc})") for e in exc.errors)
    return source


def _parse_connection(node: Located | None, checker: _Checker) -> ConnectionSettings:
    settings = ConnectionSettings()
    if node is None:
        return settings
    ports = {p.name: p for p in CONNECTION_PORTS}
    if not checker.mapping(node, "connection", {p.name: p.expected() for p in CONNECTION_PORTS}):
        return settings
    for key, value in node.value.items():
        if value.value is None and ports[key].default is None:
            continue
        try:
            setattr(settings, key, ports[key].check(value.value))
        except PortError as exc:
            checker.error(value.loc, str(exc))
    return settings


def load_any(path: Path | str) -> Mission | TreeSpec:
    """A mission or a tree file, told apart by their keys (``tree`` vs ``root``)."""
    path = Path(path)
    doc = yaml_source.load(path)
    if doc.is_map and "root" in doc.value and "tree" not in doc.value:
        return load_tree(path)
    return load_mission(path)
