"""The leaf registry: the loader's factory of leaves (BehaviorTree.CPP's ``registerNodeType``).

The executive knows leaves only through this table; ``behaviours`` fills it
(:func:`behaviours.leaf_registry`) and the CLI hands it to the loader, so
``executive`` never imports ``behaviours``. A user's leaves join it the same way
(:mod:`executive.tree.plugins`), each with where it came from.
"""

from __future__ import annotations

import enum
import importlib
from collections.abc import Iterator
from typing import Any

import py_trees

from executive.schema.ports import KeyPort, Port

LeafClass = type[py_trees.behaviour.Behaviour]
BT_EXEC = "bt-exec"  # the origin of the leaves in behaviours/


class LeafRole(enum.StrEnum):
    """What the executive itself needs a leaf for. A leaf class declares its roles (``roles = (LeafRole.X,)``)
    and the executive finds it by role, never by its name, so a user's leaf can take one."""

    PLAN_ROUTE = "plan_route"  # its parameters plan the route (bt-exec plan, upload, the limits at check)
    BUILD_MISSION = "build_mission"  # its parameters build the mission items
    STOP_RTL = "on_stop rtl"  # carries out on_stop: rtl (the vehicle returns when bt-exec is stopped)
    STOP_LAND = "on_stop land"  # carries out on_stop: land
    CHANGES = "changes"  # carries out the onboard API's changes of the mission in flight (executive.tree.requests)
    GROUND_CHANGES = "ground changes"  # carries out the API's PoIs added or skipped before take-off
    GEOFENCE = "geofence"  # its max_distance_m / max_altitude_m are the mission's fence (the autopilot's too)
    RETURN_ALTITUDE = "return altitude"  # its altitude_m is the autopilot's RTL altitude: under the fence's ceiling


class LeafRegistry:
    """Leaf classes by the name a tree file uses for them, with the ports each declares.

    A leaf may be registered from an index of its ports (:meth:`register_indexed`: bt-exec's own, from
    behaviours/ports_index.py): a tree is then parsed and checked without importing the leaf's module, which is
    imported the first time its class is asked for (to build it, or to read its docstring)."""

    def __init__(self) -> None:
        self._leaves: dict[str, LeafClass] = {}
        self._modules: dict[str, str] = {}  # an indexed leaf whose class is not imported yet -> its module
        self._branches: dict[str, str | None] = {}  # an indexed leaf -> its emergency branch
        self._ports: dict[str, tuple[Port, ...]] = {}
        self._roles: dict[LeafRole, str] = {}
        self._origins: dict[str, str] = {}
        self._skipped: dict[str, str] = {}  # a class a leaves: file defines that is not a leaf -> why

    def register(self, cls: LeafClass, name: str | None = None, origin: str = BT_EXEC) -> LeafClass:
        """Add ``cls`` under ``name`` (its class name by default). ValueError on a name or role another leaf
        has (naming both origins), TypeError on a class that is not a leaf or declares its ports wrongly."""
        key = name or cls.__name__
        if not (isinstance(cls, type) and issubclass(cls, py_trees.behaviour.Behaviour)):
            raise TypeError(f"{key} is not a leaf class (a py_trees Behaviour, e.g. behaviours.base.Leaf)")
        if key in self and self[key] is not cls:
            raise ValueError(f"leaf {key!r} from {origin} clashes with the leaf {key!r} from {self._origins[key]}")
        ports = getattr(cls, "ports", ())
        if not all(isinstance(p, Port) for p in ports):
            raise TypeError(f"{key}.ports must be a tuple of executive.schema.ports.Port")
        untyped = [p.name for p in ports if isinstance(p, KeyPort) and p.of is None]
        if untyped:
            raise TypeError(f"{key}: key port {untyped[0]} says no type (reads(..., of=TYPE))")
        roles = tuple(getattr(cls, "roles", ()))
        if not all(isinstance(r, LeafRole) for r in roles):
            raise TypeError(f"{key}.roles must be a tuple of executive.tree.registry.LeafRole")
        for role in roles:
            if self._roles.get(role, key) != key:
                other = self._roles[role]
                raise ValueError(f"leaves {other!r} (from {self._origins[other]}) and {key!r} (from {origin}) "
                                 f"both declare the role {role}")
        self._leaves[key] = cls
        self._origins[key] = origin
        self._ports[key] = tuple(ports)
        self._roles.update(dict.fromkeys(roles, key))
        return cls

    def register_indexed(self, name: str, module: str, ports: tuple[Port, ...], roles: tuple[LeafRole, ...],
                         branch: str | None) -> None:
        """Add leaf ``name``, class ``name`` of ``module``, by its index entry: its class is imported when first
        asked for. The index is generated from the classes (a test holds them equal), so nothing is checked here."""
        self._modules[name] = module
        self._branches[name] = branch
        self._origins[name] = BT_EXEC
        self._ports[name] = ports
        self._roles.update(dict.fromkeys(roles, name))

    def indexed(self, name: str) -> bool:
        """True where ``name`` was registered from the ports index (so that its ports and constructor are bt-exec's
        own, whether or not its class is imported yet)."""
        return name in self._branches

    def branch(self, name: str) -> str | None:
        """The emergency branch the leaf's condition names (its class's ``branch``), without importing it."""
        if name in self._branches:
            return self._branches[name]
        branch = getattr(self[name], "branch", None)
        return None if branch is None else str(branch)

    def skip(self, name: str, why: str) -> None:
        """Note a class a plugin defines but that cannot be a leaf, so a tree naming it is told ``why``."""
        self._skipped.setdefault(name, why)

    def skipped(self, name: str) -> str | None:
        """Why ``name``, a class a plugin defines, is not a leaf; None if no plugin skipped it."""
        return None if name in self else self._skipped.get(name)

    def for_role(self, role: LeafRole) -> str | None:
        """The name of the leaf that declares ``role``, or None."""
        return self._roles.get(role)

    def roles(self, name: str) -> tuple[LeafRole, ...]:
        return tuple(role for role, key in self._roles.items() if key == name)

    def origin(self, name: str) -> str:
        """Where the leaf came from: bt-exec, a package's entry point, or a file's ``leaves:``."""
        return self._origins[name]

    def ports(self, name: str) -> tuple[Port, ...]:
        return self._ports[name]

    def build(self, name: str, label: str, params: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        """A new leaf: the class's constructor checks ``params`` against its ports again."""
        return self[name](name=label, **params)

    def __contains__(self, name: object) -> bool:
        return name in self._origins

    def __getitem__(self, name: str) -> LeafClass:
        module = self._modules.pop(name, None)
        if module is not None:
            self._leaves[name] = getattr(importlib.import_module(module), name)
        return self._leaves[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._origins)

    def __len__(self) -> int:
        return len(self._origins)

    def items(self) -> Iterator[tuple[str, LeafClass]]:
        return iter([(name, self[name]) for name in self._origins])

    def names(self) -> list[str]:
        return sorted(self._origins)
