"""A tree file's ``inputs:``: the blackboard keys that programs beside the executive set through the onboard API
(executive.api), each with its type, range and default, declared where the tree that reads them is."""

from __future__ import annotations

from typing import Any

from executive.schema.checker import Checker
from executive.schema.ports import Port, PortError
from executive.schema.yaml_source import Located
from executive.tree.runner_keys import KEYS

INPUT_TYPES: dict[str, type] = {"bool": bool, "int": int, "float": float, "str": str}
INPUT_KEYS = {"type": "bool | int | float | str", "default": "a value of that type (default: false, 0 or \"\")",
              "minimum": "a number (int, float)", "maximum": "a number (int, float)",
              "choices": "a list of the values allowed", "doc": "text"}
INPUTS_EXPECTED = "a mapping of name: {type, default, minimum, maximum, choices, doc}"
_ZERO: dict[type, Any] = {bool: False, int: 0, float: 0.0, str: ""}


def parse_inputs(node: Located | None, checker: Checker, into: dict[str, Port]) -> None:
    """Each input of ``node`` into ``into`` as a Port (its name, type, range, default); errors with file:line."""
    if node is None:
        return
    if not node.is_map:
        checker.error(node.loc, f"inputs must be {INPUTS_EXPECTED}")
        return
    for name, entry in node.value.items():
        loc = node.key_locs[name]
        if name in KEYS:
            checker.error(loc, f"input {name!r} is a key the runner writes; name the input otherwise")
            continue
        if not checker.mapping(entry, f"input {name!r}", INPUT_KEYS, required=("type",)):
            continue
        v = entry.value
        tname = v["type"].value
        if tname not in INPUT_TYPES:
            checker.error(v["type"].loc, f"input {name!r}: type must be one of {', '.join(INPUT_TYPES)}, "
                                         f"not {tname!r}")
            continue
        kind = INPUT_TYPES[tname]
        bounds = {}
        for bound in ("minimum", "maximum"):
            if bound in v:
                value = v[bound].value
                if kind not in (int, float) or not isinstance(value, (int, float)) or isinstance(value, bool):
                    checker.error(v[bound].loc, f"input {name!r}: {bound} must be a number, for an int or float")
                    continue
                bounds[bound] = float(value)
        choices = None
        if "choices" in v:
            if not v["choices"].is_list or not v["choices"].value:
                checker.error(v["choices"].loc, f"input {name!r}: choices must be a list of values")
                continue
            choices = tuple(c.value for c in v["choices"].value)
        port = Port(name, kind, _ZERO[kind], str(v["doc"].value) if "doc" in v else "", choices,
                    bounds.get("minimum"), bounds.get("maximum"))
        try:
            if choices:
                for c in choices:
                    Port(name, kind).check(c)
            default = v["default"].plain() if "default" in v else (
                choices[0] if choices else (bounds.get("minimum", _ZERO[kind]) if kind is not bool else False))
            if kind is int and "default" not in v:
                default = int(default)
            port = Port(name, kind, port.check(default), port.doc, choices, port.minimum, port.maximum)
        except PortError as exc:
            checker.error(v.get("default", entry).loc, f"input {name!r}: default or choice: {exc}")
            continue
        if name in into and into[name] != port:
            checker.error(loc, f"input {name!r} is declared twice, differently")
            continue
        into[name] = port
