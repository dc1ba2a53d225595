"""YAML with positions: every value remembers ``file:line:col``.

PyYAML's composer keeps a mark on each node; :func:`load` turns the node
graph into :class:`Located` values so the loader can name the exact place of
every error. Duplicate keys, which PyYAML silently accepts, are errors here.
"""

from __future__ import annotations

import io
import re
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from executive.schema.encoding import other_encoding


class Loc(NamedTuple):  # one compiled method at import, where a frozen dataclass has six
    file: str
    line: int  # 1-based
    col: int  # 1-based

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


class SchemaError(Exception):
    """One problem in an input file, at a place."""

    def __init__(self, loc: Loc | str, message: str):
        super().__init__(f"{loc}: {message}")
        self.loc = loc
        self.message = message


class Problems(Exception):
    """Every problem found in one validation pass."""

    def __init__(self, errors: list[SchemaError]):
        super().__init__("\n".join(str(e) for e in errors))
        self.errors = errors


class Located:
    """A YAML value with its place; maps keep each key's place too. (A plain class, as the loader's other nodes:
    a dataclass's methods are compiled at import by every command that reads a file, and none is used.)"""

    __slots__ = ("key_locs", "loc", "value")

    def __init__(self, value: Any, loc: Loc, key_locs: dict[str, Loc] | None = None) -> None:
        self.value = value  # dict[str, Located] | list[Located] | scalar
        self.loc = loc
        self.key_locs = {} if key_locs is None else key_locs

    def __repr__(self) -> str:
        return f"Located({self.value!r}, {self.loc})"

    @property
    def is_map(self) -> bool:
        return isinstance(self.value, dict)

    @property
    def is_list(self) -> bool:
        return isinstance(self.value, list)

    def plain(self) -> Any:
        """The value without positions."""
        if self.is_map:
            return {k: v.plain() for k, v in self.value.items()}
        if self.is_list:
            return [v.plain() for v in self.value]
        return self.value




# YAML 1.2's core schema float (https://yaml.org/spec/1.2.2/#1032-tag-resolution): 1.5e3, 1e3, -.5 and 2.E-3 are
# numbers there, where PyYAML's YAML 1.1 rule wants a dot and a signed exponent and reads them as strings.
_YAML12_FLOAT = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")


class _Composer(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # type: ignore[misc]
    """libyaml's parser where PyYAML was built with it (it is, from PyPI): the same nodes and marks, ~10x faster;
    its resolver (Python's, either way) also takes YAML 1.2's floats, after YAML 1.1's ints and floats, so that an
    int stays an int and a quoted or tagged ``"1.5e3"`` stays a string."""


_Composer.add_implicit_resolver("tag:yaml.org,2002:float", _YAML12_FLOAT, list("-+.0123456789"))
_COMPOSER = _Composer


def _loc(file: str, mark: Any) -> Loc:
    return Loc(file, mark.line + 1, mark.column + 1)


def load(path: Path | str, display: str | None = None) -> Located:
    """Parse one YAML file; raises :class:`Problems` on syntax errors."""
    path = Path(path)
    name = display or str(path)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise Problems([SchemaError(f"{name}:1:1", "no such file")]) from None
    except OSError as exc:
        raise Problems([SchemaError(f"{name}:1:1", f"cannot read: {exc}")]) from exc
    return loads(_utf8(data, name), name)


def _utf8(data: bytes, name: str) -> str:
    """The text of a YAML file, which must be UTF-8 (YAML 1.2 also allows UTF-16, but a mission is edited and
    diffed as UTF-8 text; PoI files say the same, executive.mission.files)."""
    if b"\x00" not in data:  # UTF-16's zero bytes; its byte-order mark is no UTF-8, so it fails below
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError:
            pass
    other = other_encoding(data)
    if other is None:
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError as exc:
            other = "an encoding other than UTF-8", data[:exc.start].count(b"\n") + 1
    encoding, line = other
    raise Problems([SchemaError(f"{name}:{line}", f"text in {encoding}, not UTF-8: save it as UTF-8 (a text "
                                                  f"editor's encoding UTF-8) and read it again")])


def loads(text: str, name: str) -> Located:
    try:
        node = yaml.compose(io.StringIO(text), Loader=_COMPOSER)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        loc = _loc(name, mark) if mark else Loc(name, 1, 1)
        problem = exc.problem or "invalid YAML"
        if exc.context:
            problem = f"{exc.context}, {problem}"
        raise Problems([SchemaError(loc, f"YAML syntax error: {problem}")]) from exc
    except yaml.YAMLError as exc:
        raise Problems([SchemaError(Loc(name, 1, 1), f"YAML error: {exc}")]) from exc
    if node is None:
        raise Problems([SchemaError(Loc(name, 1, 1), "the file is empty; expected a mapping")])
    errors: list[SchemaError] = []
    constructor = yaml.SafeLoader(io.StringIO(""))
    result = _convert(node, name, constructor, errors, set())
    if errors:
        raise Problems(errors)
    return result


def _convert(node: Any, name: str, constructor: Any, errors: list[SchemaError], active: set[int]) -> Located:
    loc = _loc(name, node.start_mark)
    if isinstance(node, yaml.MappingNode):
        if id(node) in active:
            errors.append(SchemaError(loc, "recursive YAML alias"))
            return Located({}, loc)
        active.add(id(node))
        out: dict[str, Located] = {}
        key_locs: dict[str, Loc] = {}
        for knode, vnode in node.value:
            kloc = _loc(name, knode.start_mark)
            if not isinstance(knode, yaml.ScalarNode):
                errors.append(SchemaError(kloc, "a key must be a plain string"))
                continue
            key_value, problem = _scalar(constructor, knode)
            if problem is not None:
                errors.append(SchemaError(kloc, f"bad key: {problem}"))
                continue
            key = str(key_value)
            if key == "<<":
                errors.append(SchemaError(kloc, "YAML merge keys (<<) are not supported"))
                continue
            if key in out:
                errors.append(SchemaError(kloc, f"duplicate key {key!r} (first at line {key_locs[key].line})"))
                continue
            key_locs[key] = kloc
            out[key] = _convert(vnode, name, constructor, errors, active)
        active.discard(id(node))
        return Located(out, loc, key_locs)
    if isinstance(node, yaml.SequenceNode):
        return Located([_convert(n, name, constructor, errors, active) for n in node.value], loc)
    value, problem = _scalar(constructor, node)
    if problem is not None:
        errors.append(SchemaError(loc, f"bad value: {problem}"))
    return Located(value, loc)


def _scalar(constructor: Any, node: Any) -> tuple[Any, str | None]:
    """A scalar's value, or None and why it is none (an unknown tag, a !!timestamp that is no date)."""
    try:
        return constructor.construct_object(node), None
    except yaml.constructor.ConstructorError as exc:
        return None, str(exc.problem)
    except (ValueError, TypeError, OverflowError) as exc:
        return None, str(exc)
