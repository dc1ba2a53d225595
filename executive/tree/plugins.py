"""Leaves from outside bt-exec, taken into the registry exactly as ours are (ports, docstring, keys, roles).

Two ways in:

- a package's entry points, group ``bt_exec.leaves``: each names a leaf class (registered under the entry
  point's name) or a module (its ``LEAVES``, or else every leaf class defined in it, under the class names);
- a tree or mission file's ``leaves:``, a list of module names or ``.py`` files (relative to that file), for
  quick work without a package.

A plugin that fails to import, or gives something that is not a leaf, or a leaf whose name another leaf has,
is an error naming the plugin (and both origins for a clash): the CLI prints it and exits 2, never a traceback.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import sys
import traceback
from importlib.metadata import EntryPoint, entry_points
from pathlib import Path
from types import ModuleType
from typing import Any

import py_trees

from executive.tree.registry import LeafClass, LeafRegistry

ENTRY_POINT_GROUP = "bt_exec.leaves"


class PluginError(Exception):
    """A plugin could not be taken: the message names it and says why."""


def _is_leaf_class(obj: Any) -> bool:
    return inspect.isclass(obj) and issubclass(obj, py_trees.behaviour.Behaviour) and hasattr(obj, "ports")


def leaf_classes(module: ModuleType) -> list[LeafClass]:
    """A module's leaves: its ``LEAVES`` if it has one, else every leaf class defined in it (not imported)."""
    declared = getattr(module, "LEAVES", None)
    if declared is not None:
        return list(declared)
    return [obj for _, obj in inspect.getmembers(module, _is_leaf_class) if obj.__module__ == module.__name__]


def _why(exc: BaseException) -> str:
    """The error and where in the plugin it was raised (its last frame), without a whole traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    at = f" ({Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{at}"


def _register_all(registry: LeafRegistry, classes: list[Any], origin: str, names: list[str] | None = None) -> int:
    for n, cls in enumerate(classes):
        try:
            registry.register(cls, names[n] if names else None, origin=origin)
        except ValueError as exc:  # a clash: the message names both origins
            raise PluginError(str(exc)) from None
        except TypeError as exc:
            raise PluginError(f"{origin}: {exc}") from None
    return len(classes)


def _origin_of(ep: EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    package = f"package {dist.name} {dist.version}" if dist is not None else "a package"
    return f"{package} (entry point {ep.name} = {ep.value})"


def register_entry_points(registry: LeafRegistry) -> list[str]:
    """Every leaf the installed packages declare in group ``bt_exec.leaves``; the origins taken."""
    taken = []
    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: (e.name, e.value)):
        origin = _origin_of(ep)
        try:
            obj = ep.load()
        except Exception as exc:  # a plugin's import may raise anything
            raise PluginError(f"{origin}: cannot import it: {_why(exc)}") from None
        if isinstance(obj, ModuleType):
            classes = leaf_classes(obj)
            if not classes:
                raise PluginError(f"{origin}: module {obj.__name__} defines no leaf class")
            _register_all(registry, classes, origin)
        else:
            _register_all(registry, [obj], origin, [ep.name])
        taken.append(origin)
    return taken


_FILES: dict[Path, ModuleType] = {}


def _import_file(path: Path) -> ModuleType:
    """A ``.py`` file as a module of its own (once per file: a tree and its subtree may both name it)."""
    path = path.resolve()
    if path in _FILES:
        return _FILES[path]
    digest = hashlib.sha1(str(path).encode()).hexdigest()[:8]
    name = f"bt_exec_leaves_{path.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise ImportError(f"not a Python file: {path}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickling look classes up by module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    _FILES[path] = module
    return module


def register_named(registry: LeafRegistry, named: str, beside: Path) -> str:
    """The leaves of ``named`` (a ``.py`` file relative to ``beside``'s folder, or a module name), from a
    file's ``leaves:``. Returns the origin; PluginError says what went wrong."""
    is_file = named.endswith(".py") or "/" in named
    origin = f"{named} (leaves: of {beside.name})"
    try:
        if is_file:
            path = (beside.parent / named)
            if not path.is_file():
                raise PluginError(f"leaves: {named} is not a file (looked for {path})")
            module = _import_file(path)
        else:
            module = importlib.import_module(named)
    except PluginError:
        raise
    except Exception as exc:  # SyntaxError, ImportError, anything its top level raises
        raise PluginError(f"leaves: {named} cannot be imported: {_why(exc)}") from None
    classes = leaf_classes(module)
    if not classes:
        raise PluginError(f"leaves: {named} defines no leaf class (a class with ports, e.g. a behaviours.base.Leaf)")
    _register_all(registry, classes, origin)
    return origin
