"""Leaves from outside bt-exec, taken into the registry exactly as ours are (ports, docstring, keys, roles).

Two ways in:

- a package's entry points, group ``bt_exec.leaves``: each names a leaf class (registered under the entry
  point's name) or a module (its ``LEAVES``, or else every leaf class defined in it, under the class names);
- a tree or mission file's ``leaves:``, a list of module names or ``.py`` files (relative to that file), for
  quick work without a package.

A plain ``py_trees.behaviour.Behaviour`` subclass, as a py_trees user already has one, is a leaf too (as
BehaviorTree.CPP takes a node with no ports): it is taken with no ports and no keys, ``acts = False`` unless it
says otherwise, built as ``cls(name=...)``. A class of a ``leaves:`` file that cannot be a leaf is skipped
with the reason kept (the registry's ``skipped``), so a tree naming it is told why.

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
from pathlib import Path
from types import ModuleType
from typing import Any

import py_trees

from executive.tree.entry_points import entry_points
from executive.tree.registry import LeafClass, LeafRegistry

ENTRY_POINT_GROUP = "bt_exec.leaves"


class PluginError(Exception):
    """A plugin could not be taken: the message names it and says why."""


def _not_a_leaf(cls: type) -> str | None:
    """Why a class defined in a leaves module cannot be a leaf, or None if it can."""
    if not issubclass(cls, py_trees.behaviour.Behaviour):
        return "not a py_trees Behaviour"
    if issubclass(cls, (py_trees.composites.Composite, py_trees.decorators.Decorator)):
        return "a composite or decorator, not a leaf"
    if inspect.isabstract(cls):
        return "abstract: " + ", ".join(sorted(cls.__abstractmethods__)) + " not defined"
    if hasattr(cls, "ports"):
        return None  # a Leaf: its constructor takes the ports' parameters
    if cls.__name__.startswith("_"):
        return "private (its name starts with _)"
    try:
        inspect.signature(cls).bind(name=cls.__name__)
    except TypeError:
        return f"its constructor cannot be called as {cls.__name__}(name=...): {inspect.signature(cls)}"
    except ValueError:  # no signature to read: let the build say
        pass
    return None


def sort_classes(module: ModuleType) -> tuple[list[LeafClass], dict[str, str]]:
    """A module's leaves: its ``LEAVES`` if it has one, else every leaf class defined in it (not imported);
    and each other class defined in it, with why it is not a leaf."""
    declared = getattr(module, "LEAVES", None)
    if declared is not None:
        return list(declared), {}
    taken: list[Any] = []
    skipped: dict[str, str] = {}
    for name, obj in inspect.getmembers(module, inspect.isclass):
        if obj.__module__ != module.__name__:
            continue
        why = _not_a_leaf(obj)
        if why is None:
            taken.append(obj)
        else:
            skipped[name] = why
    return taken, skipped


def leaf_classes(module: ModuleType) -> list[LeafClass]:
    """A module's leaves: its ``LEAVES`` if it has one, else every leaf class defined in it (not imported)."""
    return sort_classes(module)[0]


_PLAIN: dict[type, LeafClass] = {}


def as_leaf(cls: Any) -> Any:
    """``cls`` as the registry takes it: a Leaf (anything declaring ``ports``) as it is; a plain py_trees
    Behaviour as a subclass of its own with no ports, no keys, its roles and ``acts`` (False unless it says),
    and a ``setup`` that passes on only the keyword arguments (``vehicle=``) its own takes. Once per class, so
    a tree and its subtree naming one file give the same leaf."""
    if not (inspect.isclass(cls) and issubclass(cls, py_trees.behaviour.Behaviour)) or hasattr(cls, "ports"):
        return cls
    if cls not in _PLAIN:
        attrs: dict[str, Any] = {
            "ports": (), "acts": bool(getattr(cls, "acts", False)), "roles": tuple(getattr(cls, "roles", ())),
            "plain_behaviour": True, "__doc__": cls.__doc__, "__module__": cls.__module__,
            "__qualname__": cls.__qualname__}
        setup = inspect.signature(cls.setup)
        if not any(p.kind is p.VAR_KEYWORD for p in setup.parameters.values()):
            accepted = {n for n, p in setup.parameters.items() if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}

            def setup_taking_what_it_can(self: Any, **kwargs: Any) -> None:
                cls.setup(self, **{k: v for k, v in kwargs.items() if k in accepted})
            attrs["setup"] = setup_taking_what_it_can
        _PLAIN[cls] = type(cls.__name__, (cls,), attrs)
    return _PLAIN[cls]


def _why(exc: BaseException) -> str:
    """The error and where in the plugin it was raised (its last frame), without a whole traceback."""
    frames = traceback.extract_tb(exc.__traceback__)
    at = f" ({Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{at}"


def _register_all(registry: LeafRegistry, classes: list[Any], origin: str, names: list[str] | None = None) -> int:
    for n, cls in enumerate(classes):
        try:
            registry.register(as_leaf(cls), names[n] if names else None, origin=origin)
        except ValueError as exc:  # a clash: the message names both origins
            raise PluginError(str(exc)) from None
        except TypeError as exc:
            raise PluginError(f"{origin}: {exc}") from None
    return len(classes)


def _origin_of(ep: Any) -> str:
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
    classes, skipped = sort_classes(module)
    if not classes:
        why = "; ".join(f"{name}: {reason}" for name, reason in skipped.items())
        raise PluginError(f"leaves: {named} defines no leaf class (a py_trees Behaviour taking name=, or a "
                          f"behaviours.base.Leaf)" + (f"; skipped {why}" if why else ""))
    for name, reason in skipped.items():
        registry.skip(name, f"{named} defines {name} but it is not a leaf: {reason}")
    _register_all(registry, classes, origin)
    return origin
