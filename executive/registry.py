"""The leaf registry: the loader's factory of leaves (BehaviorTree.CPP's ``registerNodeType``).

The executive knows leaves only through this table; ``behaviours`` fills it
(:func:`behaviours.leaf_registry`) and the CLI hands it to the loader, so
``executive`` never imports ``behaviours``.
"""

from __future__ import annotations

from typing import Any, Iterator, Protocol

import py_trees

from executive.ports import Port


class LeafClass(Protocol):
    """What the loader needs of a leaf class: its name, its ports, and a constructor."""

    __name__: str
    ports: tuple[Port, ...]

    def __call__(self, name: str | None = ..., **params: Any) -> py_trees.behaviour.Behaviour: ...


class LeafRegistry:
    """Leaf classes by the name a tree file uses for them."""

    def __init__(self) -> None:
        self._leaves: dict[str, LeafClass] = {}

    def register(self, cls: LeafClass, name: str | None = None) -> LeafClass:
        key = name or cls.__name__
        if key in self._leaves and self._leaves[key] is not cls:
            raise ValueError(f"leaf {key!r} is registered twice")
        self._leaves[key] = cls
        return cls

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
