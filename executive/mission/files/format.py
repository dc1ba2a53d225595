"""What a PoI or mission file format is to the executive: how it is told, read and written.

One :class:`Format` per format; :mod:`executive.mission.files.registry` keeps the table of them, and reading,
``--format``, a mission's ``pois: {format: ...}`` and ``-o FILE`` all go through that table.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from executive.mission.files.document import MissionDocument
from executive.schema.yaml_source import SchemaError

if TYPE_CHECKING:
    from executive.mission.files.written import Written

_UNREAD = object()


class Content:
    """A file as a format sees it: its bytes, and its text if the bytes are UTF-8 text (else ``text`` is None)."""

    __slots__ = ("_json", "data", "path", "text")

    def __init__(self, path: Path, data: bytes, text: str | None) -> None:
        self.path, self.data, self.text = path, data, text
        self._json: Any = _UNREAD

    @property
    def is_json(self) -> bool:
        return self.text is not None and self.text.lstrip().startswith(("{", "["))

    def json(self) -> Any:
        """The text parsed as JSON, once; raises :class:`SchemaError` at the line of a syntax error."""
        if self._json is _UNREAD:
            from executive.schema.json_source import load_json
            assert self.text is not None
            self._json = load_json(self.path, self.text)
        return self._json


@dataclass(frozen=True, eq=False)  # a format is the one registered: compared by identity
class Format:
    """A file format: its name (what ``--format`` and ``pois: {format: ...}`` say), the line that describes it, the
    suffixes that suggest it, how its content is told from the others' and how it is read and written.

    Reading ``auto``: a text file is offered to each text format's ``sniff`` in the order registered (JSON only to
    the ``json`` formats), then to each ``refuse`` (content that is recognisably something bt-exec does not read,
    said with its line), then read by the ``by_name`` format its suffix names. A binary file is offered to each
    binary format's ``sniff``; the binary formats without one are tried in turn, each one's error said."""

    name: str
    label: str  # one line: what it is and who makes it
    read: Callable[[Content], MissionDocument]
    suffixes: tuple[str, ...] = ()  # what a name suggests (lower case, with the dot)
    text: bool = True  # it reads UTF-8 text
    binary: bool = False  # it reads bytes (a text format too, if ``sniff`` accepts the bytes: KMZ)
    json: bool = False  # its text is JSON
    told_by: str = ""  # what tells a JSON format's document apart (said when a JSON file is none of them)
    sniff: Callable[[Content], bool] | None = None  # the content is this format's
    refuse: Callable[[Content], SchemaError | None] | None = None  # content it recognises and refuses
    by_name: bool = False  # text no format recognises is read as this one when its suffix is one of ``suffixes``
    mission: bool = False  # it holds a mission's own items (not only PoIs)
    write: Callable[[Written], str] | None = None  # the file's text
    writes: tuple[str, ...] = ()  # the suffixes ``write`` is chosen by
    title: str = ""  # a short name, for a sentence ("a QGC WPL")
    keeps_fence: bool = False  # ``write`` keeps the fence and rally points

    def __post_init__(self) -> None:
        if bool(self.write) != bool(self.writes):
            raise ValueError(f"format {self.name!r}: a writer needs the suffixes it writes, and the suffixes a writer")
        if not (self.text or self.binary):
            raise ValueError(f"format {self.name!r} reads neither text nor bytes")
