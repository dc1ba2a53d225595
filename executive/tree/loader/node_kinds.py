"""The node kinds that are not leaves (sequence, selector, guard, ...): their keys and builders."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import py_trees

from executive.schema.ports import Port
from executive.tree.timeout import Timeout

Behaviour = py_trees.behaviour.Behaviour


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
    return Timeout(label, kids[0], duration=p["seconds"])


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


class NodeKind:
    """A node kind of the table below: its keys, its children, its builder. (A plain class: a dataclass's
    generated methods, compiled at import, would cost every command that reads a tree, and none is used.)"""

    __slots__ = ("build", "children", "doc", "extra_nodes", "keys")

    def __init__(self, keys: tuple[Port, ...], children: str | None,
                 build: Callable[[str, dict[str, Any], list[Behaviour]], Behaviour],
                 extra_nodes: tuple[str, ...] = (), doc: str = "") -> None:
        self.keys = keys
        self.children = children  # "children" (list), "child" (one) or None
        self.build = build
        self.extra_nodes = extra_nodes  # keys holding one node besides the child (guard's condition)
        self.doc = doc


NAME_PORT = Port("name", str, None, "the node's name in logs and diagrams")


MEMORY_DOC = "true: resume at the running child; false: start again from the first child every tick"


NODE_KINDS: dict[str, NodeKind] = {
    "sequence": NodeKind((NAME_PORT, Port("memory", bool, doc=MEMORY_DOC)), "children", _sequence,
                         doc="children in order until one fails"),
    "selector": NodeKind((NAME_PORT, Port("memory", bool, doc="true: resume at the running child; "
                                      "false: re-check higher-priority children every tick")),
                         "children", _selector, doc="children in order until one succeeds"),
    "parallel": NodeKind((NAME_PORT, Port("policy", str, "all", choices=("all", "one")),
                          Port("synchronise", bool, False)),
                         "children", _parallel, doc="all children every tick"),
    "timeout": NodeKind((NAME_PORT, Port("seconds", float, minimum=0.0)), "child", _timeout,
                        doc="FAILURE when the child runs longer than seconds"),
    "retry": NodeKind((NAME_PORT, Port("attempts", int, minimum=1)), "child", _retry,
                      doc="runs the child again after a failure, up to attempts times"),
    "inverter": NodeKind((NAME_PORT,), "child", _inverter, doc="SUCCESS <-> FAILURE"),
    "oneshot": NodeKind((NAME_PORT, Port("policy", str, "on_success", choices=("on_success", "on_completion"))),
                        "child", _oneshot,
                        doc="runs the child to success (or completion) once; then returns that result"),
    "guard": NodeKind((NAME_PORT,), "child", _guard, extra_nodes=("condition",),
                      doc="runs the child while the condition succeeds, checked every tick"),
}
