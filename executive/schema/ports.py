"""Ports: the parameters a leaf takes, declared once on its class.

The loader validates YAML against them, the renderer shows them, and the
leaf's constructor checks them again when built directly (in tests).
"""

from __future__ import annotations

import enum
import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal


class _Required:
    """The default of a port, or a tree parameter, that has none: it must be given."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()

_TYPE_NAMES = {float: "a number", int: "a whole number", bool: "true or false", str: "a string",
               list: "a list"}


class PortError(ValueError):
    pass


@dataclass(frozen=True)
class Port:
    name: str
    type: type
    default: Any = REQUIRED
    doc: str = ""
    choices: tuple[Any, ...] | None = None
    minimum: float | None = None
    maximum: float | None = None

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def expected(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(str(c)) if isinstance(c, str) else repr(c) for c in self.choices)
        text = _TYPE_NAMES.get(self.type, self.type.__name__)
        if self.minimum is not None and self.maximum is not None:
            text += f" from {self.minimum:g} to {self.maximum:g}"
        elif self.minimum is not None:
            text += f" >= {self.minimum:g}"
        elif self.maximum is not None:
            text += f" <= {self.maximum:g}"
        return text

    def check(self, value: Any) -> Any:
        """The value converted to the port's type, or :class:`PortError`."""
        t = self.type
        ok = True
        if t is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
            if ok:
                value = float(value)
                ok = not math.isnan(value)
        elif t is int:
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif t is bool:
            ok = isinstance(value, bool)
        elif t is str:
            ok = isinstance(value, str)
        elif t is list:
            ok = isinstance(value, (list, tuple))
            if ok:
                value = tuple(value)
        if ok and self.choices is not None:
            ok = value in self.choices
        if ok and self.minimum is not None and t in (int, float):
            ok = value >= self.minimum
        if ok and self.maximum is not None and t in (int, float):
            ok = value <= self.maximum
        if not ok:
            raise PortError(f"{self.name} must be {self.expected()}, not {value!r}")
        return value

    def describe(self) -> str:
        default = "" if self.required else f" = {self.default!r}"
        return f"{self.name}: {self.expected()}{default}"


class Output(enum.StrEnum):
    """What the executive itself reads of a leaf's outputs (the run's summary, the flight log, the onboard API,
    ``--resume``), declared on the leaf's key port (``writes(..., role=Output.PROGRESS)``) and found by it through
    the tree's remapping, whatever the port or its key are named (executive.tree.outputs). The value is the name
    the flight log and the API give it."""

    MISSION_PLAN = "mission_plan"  # MissionPlan: the items uploaded
    PROGRESS = "progress"  # Progress: the PoIs reached
    ROUTE = "route"  # RoutePlan: the order the PoIs are flown in
    MISSION_CHANGES = "mission_changes"  # MissionChanges: the mission's changes in flight
    POIS = "pois"  # list[Poi]: the PoIs, as read (and put in flight order)
    UPLOAD = "upload"  # UploadReport: how the mission's upload went
    TRANSFER_PROGRESS = "transfer_progress"  # (items done, items total) of a transfer under way
    FENCE_UPLOAD = "fence_upload"  # dict[str, str]: per list (fence, rally points), what was uploaded
    FENCE_PARAMETERS = "fence_parameters"  # dict[str, float]: the fence parameters written


_KEY_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")

Access = Literal["read", "write", "update"]


@dataclass(frozen=True)
class KeyPort(Port):
    """A blackboard key a leaf reads or writes, under a default name a tree may remap.

    ``UploadMission: {plan: survey_plan}`` makes UploadMission read
    ``survey_plan`` instead of ``mission_plan``. ``update`` reads and writes.
    """

    access: Access = "read"
    optional: bool = False  # a read that may find nothing: the loader does not ask for a writer
    of: Any = None  # the type of what the key holds (MissionPlan, list[Poi], bool): readers and writers must agree
    role: Output | None = None  # what the executive reads this output as (written or updated keys only)

    def expected(self) -> str:
        return "a blackboard key name (letters, digits, _)"

    def check(self, value: Any) -> Any:
        if not isinstance(value, str) or not _KEY_NAME.match(value):
            raise PortError(f"{self.name} must be {self.expected()}, not {value!r}")
        return value

    def describe(self) -> str:
        return f"{self.name}: {self.access}s key {self.default!r} ({type_name(self.of)})"


def reads(name: str, key: str, doc: str = "", *, of: Any, optional: bool = False) -> KeyPort:
    """A key the leaf reads, under the default name ``key``, holding an ``of``."""
    return KeyPort(name, str, key, doc, access="read", optional=optional, of=of)


def writes(name: str, key: str, doc: str = "", *, of: Any, role: Output | None = None) -> KeyPort:
    """A key the leaf writes; ``role``: what the executive reads it as."""
    return KeyPort(name, str, key, doc, access="write", of=of, role=role)


def updates(name: str, key: str, doc: str = "", *, of: Any, role: Output | None = None) -> KeyPort:
    return KeyPort(name, str, key, doc, access="update", of=of, role=role)


def type_name(t: Any) -> str:
    """``list[Poi]`` for ``list[executive.mission.types.Poi]`` (the type, or its :func:`type_key`): a key's type as
    a person reads it."""
    if t is None:
        return "?"
    text = t.__name__ if isinstance(t, type) and not getattr(t, "__args__", None) else str(t)
    return re.sub(r"\b(?:[a-z_][\w]*\.)+([A-Za-z_]\w*)", r"\1", text)


def type_key(t: Any) -> str:
    """What a key holds, as text: ``bool``, ``executive.mission.types.MissionPlan``,
    ``list[executive.mission.types.Poi]``. Two key ports agree on a key's type where their texts are equal, so a
    port may name its type (the ports index does) without importing it. Text is taken as it is. One type has
    one text however it is spelt: ``Optional[X]``, ``Union[X, None]`` and ``X | None`` are ``X | None`` (the
    members of a union in order, None last), ``typing.List[X]`` is ``list[X]``."""
    import types
    import typing
    if isinstance(t, str):
        return t
    if t is None or t is type(None):
        return "None"
    if t is Ellipsis:
        return "..."
    origin, args = typing.get_origin(t), typing.get_args(t)
    if origin is typing.Union or origin is types.UnionType:
        members = sorted({type_key(a) for a in args} - {"None"})
        return " | ".join(members + (["None"] if type(None) in args else []))
    if origin is not None and args:
        return f"{type_key(origin)}[{', '.join(type_key(a) for a in args)}]"
    if isinstance(t, type):
        return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"
    return repr(t)


def key_ports(ports: tuple[Port, ...]) -> tuple[KeyPort, ...]:
    return tuple(p for p in ports if isinstance(p, KeyPort))


def bind(ports: tuple[Port, ...], params: dict[str, Any], owner: str) -> dict[str, Any]:
    """Check ``params`` against ``ports``; fill defaults. Raises :class:`PortError`."""
    known = {p.name: p for p in ports}
    for key in params:
        if key not in known:
            names = ", ".join(known) or "none"
            raise PortError(f"{owner} has no parameter {key!r} (it takes: {names})")
    out = {}
    for p in ports:
        if p.name in params:
            out[p.name] = p.check(params[p.name])
        elif p.required:
            raise PortError(f"{owner} needs parameter {p.name!r} ({p.expected()})")
        else:
            out[p.name] = p.default
    return out


def option(port: Port) -> Callable[[str], Any]:
    """An argparse ``type`` holding a command-line option to ``port``: the same type and range as the mission
    file's key, so a bad value is exit 2 with what was expected, never a hang or a silent default."""
    def parse(text: str) -> Any:
        import argparse
        try:
            value = port.type(text)
            return port.check(value)
        except (ValueError, PortError):
            raise argparse.ArgumentTypeError(f"expected {port.expected()}, not {text!r}") from None
    parse.__name__ = port.name
    return parse
