"""The file formats the executive reads and writes: one table, in the order registered.

A new format is one module making a :class:`~executive.mission.files.format.Format` and one :func:`register` (the
built-in ones are registered below). Registering makes its name a choice of ``--format`` and of a mission's
``pois: {format: ...}``, puts it in the content sniffing, gives ``show``, ``upload`` and ``check`` its suffixes
and, if it writes, ``plan -o`` and ``download -o`` its suffixes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from executive.mission.files.binary_poi import FLOAT32, FLOAT64
from executive.mission.files.csv_pois import FORMAT as CSV
from executive.mission.files.document import FileFormat
from executive.mission.files.format import Format
from executive.mission.files.geojson import FORMAT as GEOJSON
from executive.mission.files.kml import FORMAT as KML
from executive.mission.files.qgc_plan import FORMAT as PLAN
from executive.mission.files.wpl import FORMAT as WPL

_FORMATS: list[Format] = []


def register(fmt: Format) -> Format:
    """Make ``fmt`` known: its name a mission and ``--format`` may give, its files read (and written) by it."""
    if fmt.name in (FileFormat.AUTO, FileFormat.INLINE, FileFormat.SURVEY) or named(fmt.name) is not None:
        raise ValueError(f"a format {fmt.name!r} is registered already")
    _FORMATS.append(fmt)
    return fmt


def unregister(fmt: Format) -> None:
    """Forget ``fmt`` (a test's)."""
    _FORMATS.remove(fmt)


def formats() -> tuple[Format, ...]:
    """Every registered format, in the order registered."""
    return tuple(_FORMATS)


def named(name: str) -> Format | None:
    """The format called ``name``, or None."""
    return next((f for f in _FORMATS if f.name == name), None)


def by_suffix(suffix: str) -> Format | None:
    """The first format whose files are named ``suffix`` (``.csv``), or None."""
    return next((f for f in _FORMATS if suffix.lower() in f.suffixes), None)


def writer(suffix: str) -> Format | None:
    """The format that writes a file named ``suffix``, or None."""
    return next((f for f in _FORMATS if suffix.lower() in f.writes), None)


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


def _by(suffixes: Callable[[Format], tuple[str, ...]]) -> dict[str, str]:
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

for _builtin in (FLOAT64, FLOAT32, CSV, WPL, PLAN, GEOJSON, KML):
    register(_builtin)
