"""One entry-point group read from the installed distributions' ``entry_points.txt``, without importlib.metadata.

``importlib.metadata.entry_points(group=...)`` builds a ``Distribution`` and parses the whole metadata (email
headers) of every distribution on ``sys.path`` for every group: about a tenth of bt-exec's start-up. This reads
the same files for the one group asked, in the same order and with the same rule for a distribution installed
twice (the first on ``sys.path`` wins, by normalized name), and reads a distribution's ``METADATA`` headers only
for one whose entry point is taken. A ``sys.path`` entry that is not a folder (a zip or an egg file) is handed
to importlib.metadata, which reads those.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from pathlib import Path
from typing import Any

_SUFFIXES = (".dist-info", ".egg-info")


class Distribution:
    """An installed package, as its metadata folder names it; ``name``/``version`` read from its headers."""

    __slots__ = ("path",)

    def __init__(self, path: Path) -> None:
        self.path = path

    def _headers(self) -> dict[str, str]:
        for file in ("METADATA", "PKG-INFO"):
            try:
                text = (self.path / file).read_text(encoding="utf-8")
            except OSError:
                continue
            headers: dict[str, str] = {}
            for line in text.splitlines():
                if not line.strip():
                    break  # the headers end at the first blank line (RFC 822); the long description follows
                key, sep, value = line.partition(":")
                if sep and not line[0].isspace():
                    headers.setdefault(key.strip().lower(), value.strip())
            return headers
        return {}

    @property
    def name(self) -> str:
        return self._headers().get("name", "")

    @property
    def version(self) -> str:
        return self._headers().get("version", "")


class EntryPoint:
    """``name = module[:attr]`` of one group, as importlib.metadata's EntryPoint reads and loads it."""

    __slots__ = ("dist", "group", "name", "value")

    def __init__(self, name: str, value: str, group: str, dist: Distribution | None = None) -> None:
        self.name, self.value, self.group, self.dist = name, value, group, dist

    def load(self) -> Any:
        """The module, or the object ``attr`` names in it (importlib.metadata.EntryPoint.load)."""
        match = re.match(r"(?P<module>[\w.]+)\s*(:\s*(?P<attr>[\w.]+)\s*)?((?P<extras>\[.*\])\s*)?$", self.value)
        if match is None:
            raise ValueError(f"entry point {self.name} = {self.value}: not module[:attr]")
        obj: Any = importlib.import_module(match.group("module"))
        for attr in (match.group("attr") or "").split(".") if match.group("attr") else ():
            obj = getattr(obj, attr)
        return obj


def _normalized(stem: str) -> str:
    """A distribution's name from its folder's stem (``acme_leaves-1.2``), as importlib.metadata compares them."""
    return re.sub(r"[-_.]+", "_", stem.partition("-")[0]).lower()


def _group(text: str, group: str) -> list[tuple[str, str]]:
    """The ``name = value`` lines of section ``[group]`` of an entry_points.txt (an INI file)."""
    found: list[tuple[str, str]] = []
    inside = False
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line.startswith(("#", ";")):
            continue
        if line.startswith("[") and line.endswith("]"):
            inside = line[1:-1].strip() == group
        elif inside:
            name, sep, value = line.partition("=")
            if sep:
                found.append((name.strip(), value.strip()))
    return found


def entry_points(group: str) -> list[Any]:
    """The entry points of ``group`` of every distribution on ``sys.path``, in importlib.metadata's order."""
    folders = [entry or "." for entry in sys.path]  # plain strings: a Path per distribution costs more than it reads
    if any(os.path.isfile(folder) for folder in folders):  # a zip on the path: importlib.metadata reads inside it
        from importlib.metadata import entry_points as scan
        return list(scan(group=group))
    seen: set[str] = set()
    found: list[Any] = []
    for folder in folders:
        try:
            names = sorted(os.listdir(folder))
        except OSError:
            continue
        for name in names:
            if not name.lower().endswith(_SUFFIXES):
                continue
            key = _normalized(name.rsplit(".", 1)[0])
            if key in seen:
                continue
            seen.add(key)
            try:
                with open(os.path.join(folder, name, "entry_points.txt"), encoding="utf-8") as file:
                    text = file.read()
            except OSError:
                continue
            dist = Distribution(Path(folder, name))
            found += [EntryPoint(n, v, group, dist) for n, v in _group(text, group)]
    return found
