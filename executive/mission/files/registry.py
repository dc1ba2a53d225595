"""The file formats the executive reads and writes: one table, in the order registered.

A new format is one module making a :class:`~executive.mission.files.format.Format` and one :func:`register` (the
built-in ones are registered below). Registering makes its name a choice of ``--format`` and of a mission's
``pois: {format: ...}``, puts it in the content sniffing, gives ``show``, ``upload`` and ``check`` its suffixes
and, if it writes, ``plan -o`` and ``download -o`` its suffixes.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping

from executive.mission.files.document import FileFormat
from executive.mission.files.format import Format


class Deferred:
    """A built-in format whose module is not read yet: what the table needs of it before then (its name, label
    and suffixes; tests/executive/mission/files/test_formats.py holds them to the format's own), and where the
    format is. Its module is imported when the format is asked for by name, by suffix, or to tell a file's."""

    __slots__ = ("label", "module", "name", "suffixes", "writes")

    def __init__(self, name: FileFormat, module: str, label: str, suffixes: tuple[str, ...] = (),
                 writes: tuple[str, ...] = ()) -> None:
        self.name, self.module, self.label, self.suffixes, self.writes = name, module, label, suffixes, writes

    def load(self) -> Format:
        """The format itself: ``module:name``, the module's ``FORMAT`` or its constant of that name."""
        module, _, attr = self.module.partition(":")
        fmt: Format = getattr(importlib.import_module(module), attr or "FORMAT")
        return fmt


_FORMATS: list[Format | Deferred] = []


def register(fmt: Format) -> Format:
    """Make ``fmt`` known: its name a mission and ``--format`` may give, its files read (and written) by it."""
    _add(fmt)
    return fmt


def _add(fmt: Format | Deferred) -> None:
    if fmt.name in (FileFormat.AUTO, FileFormat.INLINE, FileFormat.SURVEY) or any(f.name == fmt.name
                                                                                   for f in _FORMATS):
        raise ValueError(f"a format {fmt.name!r} is registered already")
    _FORMATS.append(fmt)


def unregister(fmt: Format) -> None:
    """Forget ``fmt`` (a test's)."""
    _FORMATS.remove(fmt)


def _loaded(at: int) -> Format:
    """The format at ``at`` in the table, its module imported now if it was deferred."""
    entry = _FORMATS[at]
    if isinstance(entry, Deferred):
        _FORMATS[at] = entry = entry.load()
    return entry


def _first(matches: Callable[[Format | Deferred], bool]) -> Format | None:
    at = next((i for i, f in enumerate(_FORMATS) if matches(f)), None)
    return None if at is None else _loaded(at)


def formats() -> tuple[Format, ...]:
    """Every registered format, in the order registered (each deferred one's module imported now)."""
    return tuple(_loaded(i) for i in range(len(_FORMATS)))


def named(name: str) -> Format | None:
    """The format called ``name``, or None."""
    return _first(lambda f: f.name == name)


def by_suffix(suffix: str) -> Format | None:
    """The first format whose files are named ``suffix`` (``.csv``), or None."""
    return _first(lambda f: suffix.lower() in f.suffixes)


def writer(suffix: str) -> Format | None:
    """The format that writes a file named ``suffix``, or None."""
    return _first(lambda f: suffix.lower() in f.writes)


class _Table(Mapping[str, str]):
    """A view of the table as it is when read: what ``pairs()`` gives, a name or suffix to a format's."""

    def __init__(self, pairs: Callable[[], dict[str, str]]) -> None:
        self._pairs = pairs

    def __getitem__(self, key: str) -> str:
        return self._pairs()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._pairs())

    def __len__(self) -> int:
        return len(self._pairs())

    def __repr__(self) -> str:
        return repr(self._pairs())


def _by(suffixes: Callable[[Format | Deferred], tuple[str, ...]]) -> dict[str, str]:
    """Each suffix to the first format (in the order registered) that has it."""
    out: dict[str, str] = {}
    for f in _FORMATS:
        for suffix in suffixes(f):
            out.setdefault(suffix, str(f.name))
    return out


# The formats a mission or --format can name, each with its line.
LABELS: Mapping[str, str] = _Table(lambda: {FileFormat.AUTO.value: "decided by the file's content and name",
                                            **{str(f.name): f.label for f in _FORMATS}})
# What a name suggests, when the content alone does not decide (suffix: format).
SUFFIXES: Mapping[str, str] = _Table(lambda: _by(lambda f: f.suffixes))
# The suffixes bt-exec writes (suffix: format).
WRITERS: Mapping[str, str] = _Table(lambda: _by(lambda f: f.writes))

# The built-in formats, each imported when it is first needed: `bt-exec check` of a mission whose PoIs are a
# binary .poi never reads the KML, CSV, WPL, plan or GeoJSON readers.
BUILTIN = (
    Deferred(FileFormat.FLOAT64, "executive.mission.files.binary_poi:FLOAT64",
             "binary .poi: little-endian float64 (lat, lon) pairs", (".poi",)),
    Deferred(FileFormat.FLOAT32, "executive.mission.files.binary_poi:FLOAT32",
             "binary .poi: little-endian float32 (lat, lon) pairs"),
    Deferred(FileFormat.CSV, "executive.mission.files.csv_pois",
             "CSV with a header row: lat, lon and optionally alt, name, hold_s, photo", (".csv",)),
    Deferred(FileFormat.WPL, "executive.mission.files.wpl",
             "QGC WPL 110 text (.waypoints, .txt) from Mission Planner, QGroundControl or MAVProxy",
             (".waypoints", ".txt"), (".waypoints", ".txt")),
    Deferred(FileFormat.PLAN, "executive.mission.files.qgc_plan",
             "QGroundControl .plan JSON (and its older .mission JSON)", (".plan", ".mission"), (".plan",)),
    Deferred(FileFormat.GEOJSON, "executive.mission.files.geojson",
             "GeoJSON Point, MultiPoint and LineString features", (".geojson", ".json")),
    Deferred(FileFormat.KML, "executive.mission.files.kml",
             "KML or KMZ (Google Earth): Placemarks' Points, LineStrings and gx:Tracks", (".kml", ".kmz"), (".kml",)),
)
for _builtin in BUILTIN:
    _add(_builtin)
