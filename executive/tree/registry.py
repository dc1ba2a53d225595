"""The leaf registry: the loader's factory of leaves (BehaviorTree.CPP's ``registerNodeType``).

The executive knows leaves only through this table; ``behaviours`` fills it
(:func:`behaviours.leaf_registry`) and the CLI hands it to the loader, so
``executive`` never imports ``behaviours``.
"""

from __future__ import annotations

from typing import Any, Iterator

import py_trees

from executive.schema.ports import Port

LeafClass = type[py_trees.behaviour.Behaviour]


class LeafRegistry:
    """Leaf classes by the name a tree file uses for them, with the ports each declares."""

    def __init__(self) -> None:
        self._leaves: dict[str, LeafClass] = {}
        self._ports: dict[str, tuple[Port, ...]] = {}

    def register(self, cls: LeafClass, name: str | None = None) -> LeafClass:
        key = name or cls.__name__
        if key in self._leaves and self._leaves[key] is not cls:
            raise ValueError(f"leaf {key!r} is registered twice")
        ports = getattr(cls, "ports", ())
        if not all(isinstance(p, Port) for p in ports):
            raise TypeError(f"{key}.ports must be a tuple of executive.schema.ports.Port")
        self._leaves[key] = cls
        self._ports[key] = tuple(ports)
        return cls

    def ports(self, name: str) -> tuple[Port, ...]:
        return self._ports[name]

    def build(self, name: str, label: str, params: dict[str, Any]) -> py_trees.behaviour.Behaviour:
        """A new leaf: the class's constructor checks ``params`` against its ports again."""
        return self._leaves[name](name=label, **params)

    def __contains__(self, name: object) -> bool:
        return name in self._leaves

    def __getitem__(self, name: str) -> LeafClass:
        return self._leaves[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._leaves)

    def __len__(self) -> int:
        return len(self._leaves)

    def items(self) -> Iterator[tuple[str, LeafClass]]:
        return iter(self._leaves.items())

    def names(self) -> list[str]:
        return sorted(self._leaves)
