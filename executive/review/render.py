"""Tree diagrams with graphviz, in py_trees' conventions, optionally coloured by a logged tick's statuses.

Shapes and fills are py_trees' own (``py_trees.display.dot_tree``): a
sequence is an orange box, a selector a cyan octagon, a parallel a gold
parallelogram, a decorator a ghost-white ellipse, a leaf a grey ellipse. The
label says whether a composite has memory (``{-}``, ``{o}``: resumes at the
running child) or is reactive (``[-]``, ``[o]``: starts again each tick), as
py_trees' unicode tree writes it. An emergency guard has a red border and its
branch's name; a subtree is a cluster labelled with its file; a leaf shows the
parameters its tree or mission set.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.tree.loader.build import labelled
from executive.tree.loader.spec import NodeSpec
from executive.tree.registry import LeafRegistry

SHAPES = {"sequence": ("box", "orange"), "guard": ("box", "orange"), "selector": ("octagon", "cyan"),
          "parallel": ("parallelogram", "gold")}
DECORATOR = ("ellipse", "ghostwhite")
LEAF = ("ellipse", "gray")
# py_trees classes drawn as py_trees draws them, for a tree known only by its built nodes (a flight log's header).
CLASS_SHAPES = {"Sequence": ("box", "orange"), "Selector": ("octagon", "cyan"),
                "Parallel": ("parallelogram", "gold")}
DECORATORS = {"OneShot", "Timeout", "Retry", "Inverter", "Repeat", "FailureIsSuccess", "SuccessIsFailure"}
STATUS_COLOURS = {"SUCCESS": "green3", "FAILURE": "red", "RUNNING": "dodgerblue", "INVALID": "gray90"}
# An emergency condition's FAILURE is "it did not fire", not a failure: drawn quiet, not red.
NOT_FIRED, NOT_FIRED_COLOUR = "not fired", "gray45"
UNITS = (("_pct", " %"), ("_mps", " m/s"), ("_min", " min"), ("_hz", " Hz"), ("_s", " s"), ("_m", " m"),
         ("_v", " V"))
FORMATS = ("svg", "png", "pdf", "dot")
INSTALL_HINT = "install graphviz for the dot program: sudo apt-get install graphviz"


class RenderError(Exception):
    """A diagram that cannot be made; the message says why."""


def not_fired(children: dict[str | None, list[str]], conditions: set[str], statuses: dict[str, str]) -> set[str]:
    """The nodes whose FAILURE only says that no emergency fired: an emergency condition (a leaf with a
    ``branch``) that failed, and a guard or selector that failed with each child one of those or not ticked.
    ``children`` maps each node to its children (the roots under None)."""
    quiet: set[str] = set()

    def visit(name: str) -> bool:
        kids = children.get(name, [])
        below = [visit(kid) for kid in kids]
        if statuses.get(name) != "FAILURE":
            return False
        if name in conditions or (any(below) and all(
                q or statuses.get(kid, "INVALID") == "INVALID" for kid, q in zip(kids, below))):
            quiet.add(name)
            return True
        return False
    for root in children.get(None, []):
        visit(root)
    return quiet


def _status_attrs(status: str, quiet: bool) -> tuple[dict[str, str], str]:
    """Graphviz attributes and the label line of a node's status."""
    if quiet:
        return {"color": NOT_FIRED_COLOUR, "penwidth": "2"}, f"[{NOT_FIRED}]"
    return {"color": STATUS_COLOURS.get(status, "black"), "penwidth": "3"}, f"[{status}]"


def _value(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return f"{key}: {str(value).lower()}"
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if isinstance(value, (tuple, list)):
        return f"{key}: {', '.join(map(str, value)) or '-'}"
    unit = next((u for suffix, u in UNITS if key.endswith(suffix)), "")
    return f"{key} {value}{unit}"


def _label(node: NodeSpec, name: str, registry: LeafRegistry) -> tuple[str, str, str]:
    """(text, shape, fill) of one node."""
    params = {k: v for k, v in node.params.items() if k != "name"}
    if node.is_leaf:
        lines = [name] + ([node.kind] if name != node.kind else [])
        lines += [_value(k, v) for k, v in params.items()]
        return "\n".join(lines), *LEAF
    if node.kind == "guard":
        branch = registry.branch(node.condition.kind) if (
            node.condition is not None and node.condition.is_leaf) else None
        head = f"guard: {branch}" if branch else f"guard {name}"
        return f"{head}\n(condition first, every tick)", *SHAPES["guard"]
    memory = params.pop("memory", None)
    if node.kind in ("sequence", "selector"):
        mark = {("sequence", True): "{-}", ("sequence", False): "[-]", ("selector", True): "{o}",
                ("selector", False): "[o]"}[(node.kind, bool(memory))]
        kind = "memory" if memory else "reactive"
        return f"{mark} {name}\n{node.kind}, {kind}", *SHAPES[node.kind]
    if node.kind == "parallel":
        return f"/_/ {name}\n" + ", ".join(_value(k, v) for k, v in params.items()), *SHAPES["parallel"]
    extra = ", ".join(_value(k, v) for k, v in params.items())
    return f"{name}\n{node.kind}" + (f", {extra}" if extra else ""), *DECORATOR


def statuses_at(log_path: Path, tick: int | None = None) -> tuple[dict[str, str], int]:
    """Every node's status at ``tick`` (default: the last) from a JSON-lines tick log, and the tick used."""
    from executive.review.replay import ReplayError, records
    status: dict[str, str] = {}
    last = 0
    try:
        for _, record in records(log_path):
            t = record["tick"]
            if tick is not None and t > tick:
                break
            status.update(record.get("nodes") or {})
            last = t
    except ReplayError as exc:
        raise RenderError(str(exc)) from None
    return status, last


@dataclass
class Diagram:
    source: str  # the dot text
    # Each node's name (as the built tree and the flight log name it) -> its SVG element's id; an edge's SVG id
    # is "PARENT-CHILD" of those ids. The live view colours the drawing by these.
    ids: dict[str, str] = field(default_factory=dict)

    def svg(self) -> str:
        """The drawing as SVG text (from its ``<svg`` element on). Raises RenderError without ``dot``."""
        if shutil.which("dot") is None:
            raise RenderError(f"no `dot` program; {INSTALL_HINT}")
        import graphviz
        try:
            text: str = graphviz.Source(self.source).pipe(format="svg").decode()
        except graphviz.ExecutableNotFound:
            raise RenderError(f"no `dot` program; {INSTALL_HINT}") from None
        return text[text.index("<svg"):]

    def write(self, out: Path) -> str:
        """Write ``out`` (.svg, .png, .pdf or .dot); returns the format. Raises RenderError."""
        fmt = out.suffix.lstrip(".").lower()
        if fmt not in FORMATS:
            raise RenderError(f"{out}: cannot render .{fmt}; expected one of .{', .'.join(FORMATS)}")
        if fmt == "dot":
            out.write_text(self.source)
            return fmt
        if shutil.which("dot") is None:
            dot_file = out.with_suffix(".dot")
            dot_file.write_text(self.source)
            raise RenderError(f"no `dot` program: wrote {dot_file} instead of {out}; {INSTALL_HINT}")
        import graphviz
        try:
            data = graphviz.Source(self.source).pipe(format=fmt)
        except graphviz.ExecutableNotFound:
            raise RenderError(f"no `dot` program; {INSTALL_HINT}") from None
        out.write_bytes(data)
        return fmt


def diagram(root: NodeSpec, registry: LeafRegistry, title: str, root_file: str,
            statuses: dict[str, str] | None = None) -> Diagram:
    """The tree under ``root`` (resolved: parameters filled in) as a graphviz diagram."""
    import graphviz
    g = graphviz.Digraph("tree", graph_attr={"rankdir": "TB", "label": title, "labelloc": "t", "fontsize": "16",
                                             "fontname": "Helvetica", "nodesep": "0.25", "ranksep": "0.45"},
                         node_attr={"fontname": "Helvetica", "fontsize": "11", "style": "filled"},
                         edge_attr={"fontname": "Helvetica", "fontsize": "10"})
    nodes = labelled(root, registry)
    ids = {id(node): f"n{i}" for i, (node, _) in enumerate(nodes)}
    quiet: set[str] = set()
    if statuses is not None:
        name_of = {id(node): name for node, name in nodes}
        children: dict[str | None, list[str]] = {None: [name_of[id(root)]]}
        for node, name in nodes:
            children[name] = [name_of[id(k)] for k in ([node.condition] if node.condition else []) + node.children]
        conditions = {name for node, name in nodes
                      if node.is_leaf and registry.branch(node.kind) is not None}
        quiet = not_fired(children, conditions, statuses)
    clusters: dict[str, Any] = {}
    for node, name in nodes:
        text, shape, fill = _label(node, name, registry)
        attrs = {"shape": shape, "fillcolor": fill, "id": ids[id(node)]}
        if node.kind == "guard" and "guard:" in text:
            attrs.update(color="red", penwidth="3", fontcolor="red3")
        if statuses is not None:
            status_attrs, line = _status_attrs(statuses.get(name, "INVALID"), name in quiet)
            attrs.update(status_attrs)
            text += "\n" + line
        target = g
        if node.source and node.source != root_file:
            if node.source not in clusters:
                clusters[node.source] = graphviz.Digraph(
                    f"cluster_{len(clusters)}", graph_attr={"label": f"subtree {Path(node.source).name}",
                                                            "style": "rounded,dashed", "color": "gray40"})
            target = clusters[node.source]
        target.node(ids[id(node)], text, **attrs)
    for cluster in clusters.values():
        g.subgraph(cluster)
    for node, _ in nodes:
        kids = ([node.condition] if node.condition else []) + node.children
        for i, kid in enumerate(kids):
            style = {"style": "dashed", "label": "condition"} if node.kind == "guard" and i == 0 else {}
            g.edge(ids[id(node)], ids[id(kid)], id=f"{ids[id(node)]}-{ids[id(kid)]}", **style)
    return Diagram(g.source, {name: ids[id(node)] for node, name in nodes})


def log_diagram(nodes: list[dict[str, Any]], statuses: dict[str, str] | None = None) -> Diagram:
    """A tree known only by its built nodes (a flight log header's ``nodes``: name, class, parent), drawn in
    py_trees' shapes; an older log's tree, which has no ``diagram`` of its own."""
    import graphviz
    g = graphviz.Digraph("tree", graph_attr={"rankdir": "TB"}, node_attr={"fontname": "Helvetica",
                                                                          "fontsize": "10", "style": "filled"})
    ids = {n["name"]: f"n{i}" for i, n in enumerate(nodes)}
    quiet: set[str] = set()
    if statuses is not None:
        children: dict[str | None, list[str]] = {}
        for n in nodes:
            children.setdefault(n.get("parent") if n.get("parent") in ids else None, []).append(n["name"])
        quiet = not_fired(children, {n["name"] for n in nodes if n.get("branch") and n.get("leaf", True)},
                          statuses)
    for n in nodes:
        shape, fill = CLASS_SHAPES.get(n["class"], ("ellipse", "ghostwhite" if n["class"] in DECORATORS
                                                    else "gray"))
        attrs = {"shape": shape, "fillcolor": fill, "id": ids[n["name"]]}
        text = n["name"]
        if statuses is not None:
            status_attrs, line = _status_attrs(statuses.get(n["name"], "INVALID"), n["name"] in quiet)
            attrs.update(status_attrs)
            text += "\n" + line
        if n.get("branch"):
            attrs.update(fontcolor="red3")
        g.node(ids[n["name"]], text, **attrs)
        if n.get("parent") in ids:
            g.edge(ids[n["parent"]], ids[n["name"]], id=f"{ids[n['parent']]}-{ids[n['name']]}")
    return Diagram(g.source, ids)
