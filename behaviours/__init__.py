"""The leaves, and the registry that makes them known to the loader under their class names.

A leaf's module is imported on first use (``from behaviours import Arm``, or a tree that builds it): the loader
reads every leaf's ports from the ports index (behaviours/ports_index.py, generated from the leaves by
``python -m behaviours.index``), so reading and checking a tree imports none of them.
"""

from __future__ import annotations

import importlib
from typing import Any

from behaviours.ports_index import INDEX
from executive.tree.registry import LeafRegistry


def leaf_registry(from_index: bool = True) -> LeafRegistry:
    """Every leaf of this package, registered under its class name: from the ports index, each class imported
    when first built (``from_index=False``: every class imported now and registered from its own declarations)."""
    registry = LeafRegistry()
    for name, (module, ports, roles, branch) in INDEX.items():
        if from_index:
            registry.register_indexed(name, module, ports, roles, branch)
        else:
            registry.register(getattr(importlib.import_module(module), name))
    return registry


def __getattr__(name: str) -> Any:
    if name in INDEX:
        return getattr(importlib.import_module(INDEX[name][0]), name)
    if name == "LEAVES":
        return tuple(getattr(importlib.import_module(module), leaf) for leaf, (module, *_) in INDEX.items())
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [*INDEX, "LEAVES", "leaf_registry"]
