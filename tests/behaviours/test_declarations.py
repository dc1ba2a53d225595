"""Every leaf's docstring says what its declarations say: the keys it reads and writes, and whether it acts."""

import re

import pytest

from behaviours import LEAVES


def _keys(sentence: str) -> set[str]:
    return set(re.findall(r"``(\w+)``", sentence))


@pytest.mark.parametrize("cls", LEAVES, ids=lambda c: c.__name__)
def test_docstring_agrees_with_the_declarations(cls):
    doc = " ".join((cls.__doc__ or "").split())
    m = re.search(r"Reads (.*?)\. Writes (.*?)\.(?: |$)", doc)
    assert m, f"{cls.__name__}: no 'Reads … Writes …' sentence"
    reads, writes = cls.declared_keys()
    assert _keys(m.group(1)) == set(reads), f"{cls.__name__} reads {reads}"
    assert (set() if m.group(2).startswith("nothing") else _keys(m.group(2))) == set(writes), \
        f"{cls.__name__} writes {writes}"
    assert ("Acts through the vehicle interface" in doc) == cls.acts, f"{cls.__name__}.acts is {cls.acts}"


@pytest.mark.parametrize("cls", LEAVES, ids=lambda c: c.__name__)
def test_every_port_is_documented_once(cls):
    names = [p.name for p in cls.ports]
    assert len(names) == len(set(names))
    assert all(p.doc for p in cls.ports), [p.name for p in cls.ports if not p.doc]
