"""The keys the runner provides on the blackboard, and the emergency branches ``emergency`` holds: what a tree is
checked against (executive.tree.loader.keys), named here without importing the classes their values are."""

from __future__ import annotations

import enum
import importlib
import re
from typing import Any

from executive.schema.ports import type_key

_CLASS = re.compile(r"([\w.]+):(\w+)")


class Key:
    """A key the runner provides (leaves declare their own, with their types, on their key ports). A plain class,
    as a dataclass's generated methods would be compiled by every command that reads a tree."""

    __slots__ = ("doc", "fixed", "held", "name")

    def __init__(self, name: str, held: Any, doc: str, fixed: bool = False) -> None:
        self.name = name
        # The type of what it holds; or its text, each class in it as "module:Class", imported only when asked for.
        self.held = held
        self.doc = doc
        self.fixed = fixed  # the runner reads it under this name: a tree may not remap it

    @property
    def type(self) -> Any:
        if not isinstance(self.held, str):
            return self.held
        classes: dict[str, Any] = {}

        def load(m: re.Match[str]) -> str:
            alias = f"_{len(classes)}"
            classes[alias] = getattr(importlib.import_module(m.group(1)), m.group(2))
            return alias
        builtins = {"__builtins__": {"tuple": tuple, "list": list, "dict": dict}}
        return eval(_CLASS.sub(load, self.held), builtins, classes)

    @property
    def type_key(self) -> str:
        """What it holds as :func:`~executive.schema.ports.type_key` text, without importing a class it names."""
        return self.held.replace(":", ".") if isinstance(self.held, str) else type_key(self.held)


class Emergency(enum.StrEnum):
    """The emergency branches: the members ``emergency`` holds, by the names the summary and the log say."""

    LINK_LOST = "link_lost"
    PILOT_OVERRIDE = "pilot_override"
    MISSION_REPLACED = "mission_replaced"
    BATTERY_CRITICAL = "battery_critical"
    BATTERY_LOW = "battery_low"
    GEOFENCE = "geofence"


# On the blackboard before the first tick, written by the runner.
KEYS = {k.name: k for k in (
    Key("telemetry", "executive.mavlink.snapshot:Snapshot", "one consistent copy of the autopilot's telemetry",
        fixed=True),
    Key("mission", "executive.tree.blackboard:MissionContext", "the validated mission: name, PoI source, settings"),
    Key("emergency", tuple[Emergency, ...], "emergency branches that fired, in order; latched for the run", fixed=True),
    Key("emergency_detail", dict[str, str], "why each branch fired", fixed=True),
    Key("requests", "tuple[executive.tree.requests:ChangeRequest, ...]", "changes of the mission asked for and not "
        "yet answered (executive.tree.requests)", fixed=True),
)}
