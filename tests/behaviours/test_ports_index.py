"""The ports index (behaviours/ports_index.py) is the leaves' own declarations, written out: check reads a tree
from it without importing a leaf's module."""

import dataclasses

import pytest

from behaviours import index, leaf_registry
from behaviours.base import Leaf
from executive.schema.ports import KeyPort, type_key


def _plain(port):
    """A port with the type its key holds as text, as the index names it."""
    return dataclasses.replace(port, of=type_key(port.of)) if isinstance(port, KeyPort) else port


def test_the_index_is_what_the_leaves_declare():
    """Fails when a leaf's ports or roles change and the index is not written again (python -m behaviours.index)."""
    assert index.INDEX_FILE.read_text() == index.index_text(), "run: python -m behaviours.index"


def test_every_leaf_of_the_package_is_in_the_index():
    import importlib
    import pkgutil

    import behaviours
    listed = {name for _, name in index.LEAF_CLASSES}
    for info in pkgutil.iter_modules(behaviours.__path__):
        module = importlib.import_module(f"behaviours.{info.name}")
        for name, obj in vars(module).items():
            if (isinstance(obj, type) and issubclass(obj, Leaf) and obj.__module__ == module.__name__
                    and "ports" in vars(obj) and not obj.__subclasses__()):  # a base (ModeAction) is no leaf
                assert name in listed, f"{module.__name__}.{name} is a leaf the index does not list"


@pytest.mark.parametrize("name", [name for _, name in index.LEAF_CLASSES])
def test_a_leaf_from_the_index_is_the_leaf_from_its_class(name):
    indexed, built = leaf_registry(), leaf_registry(from_index=False)
    assert indexed.indexed(name) and not built.indexed(name)
    assert [_plain(p) for p in indexed.ports(name)] == [_plain(p) for p in built.ports(name)]
    assert indexed.roles(name) == built.roles(name)
    assert indexed.branch(name) == built.branch(name)
    assert indexed.origin(name) == built.origin(name)
    assert indexed[name] is built[name]  # imported on first use


def test_a_port_is_written_as_the_source_that_makes_it():
    from executive.schema.ports import REQUIRED, Output, Port  # noqa: F401 (the names the source uses)
    for _, name in index.LEAF_CLASSES:
        cls = leaf_registry()[name]
        for port in cls.ports:
            assert eval(index.port_source(port)) == _plain(port)


def test_one_key_type_has_one_text_however_it_is_spelt():
    from typing import List, Optional, Union  # noqa: UP035 (the spellings a plugin may use)

    from executive.mission.files.document import MissionDocument
    from executive.mission.types import Poi
    from executive.schema.ports import type_key
    doc = "executive.mission.files.document.MissionDocument | None"
    assert type_key(Optional[MissionDocument]) == type_key(Union[None, MissionDocument]) == doc  # noqa: UP007, UP045
    assert type_key(MissionDocument | None) == type_key(None | MissionDocument) == doc
    assert type_key(List[Poi]) == type_key(list[Poi]) == "list[executive.mission.types.Poi]"  # noqa: UP006
    assert type_key(tuple[Poi, ...]) == "tuple[executive.mission.types.Poi, ...]"
    assert type_key(int | str) == type_key(str | int) == "int | str"
