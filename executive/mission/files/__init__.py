"""PoI and mission files as field users have them, each read as what it is.

The format is decided by content and name together: a text file is never
read as binary, JSON is told apart by its keys, and a binary ``.poi`` must be a
whole number of plausible pairs. An error names the file, the line (or byte
offset, or JSON path) and the format that was tried.
"""

from __future__ import annotations

import logging
from pathlib import Path

from executive.mission.fence import FenceShape
from executive.mission.files import registry
from executive.mission.files.document import FileFormat, MissionDocument, SourceItem, pois_from_items
from executive.mission.files.format import Content, Format
from executive.mission.files.registry import LABELS as FORMATS
from executive.mission.files.registry import SUFFIXES, WRITERS
from executive.mission.types import Poi
from executive.schema.encoding import other_encoding
from executive.schema.yaml_source import Problems, SchemaError

log = logging.getLogger("bt_exec.files")
DUPLICATE_M = 0.01  # consecutive PoIs closer than this are one PoI (MISSION_ITEM_INT resolves about 1 cm)

__all__ = ["FORMATS", "SUFFIXES", "WRITERS", "FenceShape", "FileFormat", "Format", "MissionDocument", "SourceItem",
           "read_mission_file", "detect_format", "write_mission_file", "document_as_json", "item_json"]


def read_mission_file(path: Path | str, fmt: FileFormat | str = FileFormat.AUTO) -> MissionDocument:
    """Read ``path`` as ``fmt`` (or as what it is, for ``auto``); raises :class:`Problems`."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise Problems([SchemaError(f"{path}", f"cannot read: {exc.strerror or exc}")]) from None
    chosen = None if fmt == FileFormat.AUTO else registry.named(fmt)
    if chosen is None and fmt != FileFormat.AUTO:
        raise Problems([SchemaError(f"{path}", f"format {fmt!r} is not one of {', '.join(FORMATS)}")])
    try:
        doc = _read(path, data, chosen)
    except SchemaError as exc:
        raise Problems([exc]) from None
    except (TypeError, ValueError, KeyError, AttributeError, IndexError, OverflowError) as exc:
        # A shape no reader check foresaw: still a clear refusal, never a traceback.
        log.debug("reading %s", path, exc_info=True)
        raise Problems([SchemaError(f"{path}", f"not a valid {FORMATS.get(fmt, fmt)} file: unexpected "
                                               f"structure ({type(exc).__name__}: {exc})")]) from None
    pois, notes = _merged(list(doc.pois))
    if doc.is_mission:
        derived, derived_notes = pois_from_items(doc.items or (), doc.home)
        pois, merge_notes = _merged(derived)
        notes = derived_notes + merge_notes
        return MissionDocument(doc.path, doc.format, tuple(pois), doc.items, doc.home, doc.fence, doc.rally,
                               doc.notes, tuple(notes))
    return MissionDocument(doc.path, doc.format, tuple(pois), doc.items, doc.home, doc.fence, doc.rally,
                           doc.notes + tuple(notes))


def _read(path: Path, data: bytes, fmt: Format | None) -> MissionDocument:
    """``data`` read as ``fmt``, or (None) as the format its content and name say."""
    if not data:
        raise SchemaError(f"{path}", f"empty file; expected one of: {_formats_list()}")
    content = Content(path, data, _text(data))
    if content.text is None:
        sniffed = [f for f in (registry.formats() if fmt is None else (fmt,)) if f.binary and f.sniff]
        found = next((f for f in sniffed if f.sniff and f.sniff(content)), None)
        if found is not None:
            return found.read(content)
        other = other_encoding(data)
        if other is not None:
            encoding, line = other
            raise SchemaError(f"{path}:{line}", f"text in {encoding}, not UTF-8: save it as UTF-8 (a spreadsheet's "
                                                f"\"CSV UTF-8\", a text editor's encoding UTF-8) and read it again")
        if fmt is None:
            return _binary(content)
        if not fmt.binary or fmt.text:  # a text format reads bytes only when its sniff knows them (KMZ)
            raise SchemaError(f"{path}", f"is binary (not UTF-8 text), not {fmt.label}")
        return fmt.read(content)
    if fmt is None:
        fmt = _detect(content)
    elif not fmt.text:
        raise SchemaError(f"{path}:1", f"is text ({_what(content)}), not binary {fmt.name}; set format: auto, "
                                       f"or the format it is")
    return fmt.read(content)


def _text(data: bytes) -> str | None:
    """The text of ``data`` if it is UTF-8 text (a BOM dropped), else None."""
    if b"\x00" in data:
        return None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return None
    printable = sum(c.isprintable() or c in "\r\n\t" for c in text)
    return text if printable >= 0.98 * len(text) else None


def _binary(content: Content) -> MissionDocument:
    """The first binary format (without a sniff) that reads ``content``; the error says why each failed."""
    reasons = []
    for fmt in registry.formats():
        if fmt.binary and not fmt.text and fmt.sniff is None:
            try:
                return fmt.read(content)
            except SchemaError as exc:
                reasons.append(f"as {fmt.name}: {exc.loc}: {exc.message}")
    raise SchemaError(f"{content.path}", "binary, but in no binary format bt-exec reads; " + "; ".join(reasons))


def detect_format(path: Path, text: str, strict: bool = True) -> str:
    """The text format ``text`` is, by content first and then by name; raises :class:`SchemaError` if none
    (``strict``), else says what it looks like."""
    content = Content(path, text.encode(), text)
    return _detect(content).name if strict else _what(content)


def _detect(content: Content) -> Format:
    path = content.path
    candidates = [f for f in registry.formats() if f.text and f.json == content.is_json]
    found = next((f for f in candidates if f.sniff and f.sniff(content)), None)
    if found is not None:
        return found
    if content.is_json:
        raise SchemaError(f"{path}:1", "JSON, but neither " + " nor ".join(f.told_by or f.label for f in candidates))
    for fmt in registry.formats():
        refusal = fmt.refuse(content) if fmt.refuse else None
        if refusal is not None:
            raise refusal
    suffix = path.suffix.lower()
    found = next((f for f in candidates if f.by_name and suffix in f.suffixes), None)
    if found is not None:
        return found
    text = content.text or ""
    first = next((row.strip() for row in text.splitlines() if row.strip() and not row.strip().startswith("#")), "")
    raise SchemaError(f"{path}:1", f"text in no format bt-exec reads (first line {first[:60]!r}); "
                                   f"expected one of: {_formats_list()}")


def _what(content: Content) -> str:
    """What a text looks like, for a sentence: its format's name, else "JSON" or "text in no known format"."""
    try:
        return _detect(content).name
    except SchemaError:
        return "JSON" if content.is_json else "text in no known format"


def _formats_list() -> str:
    return "; ".join(f.label for f in registry.formats())


def _merged(pois: list[Poi]) -> tuple[list[Poi], list[str]]:
    """Consecutive duplicates made one, each with a note."""
    from executive.mission.geodesy import distance_m
    out: list[Poi] = []
    notes = []
    for poi in pois:
        if out and distance_m(out[-1].lat, out[-1].lon, poi.lat, poi.lon) < DUPLICATE_M:
            notes.append(f"{poi.where or 'PoI'}: the same place as the PoI before it; merged into one")
            continue
        out.append(poi)
    return out, notes


def write_mission_file(path: Path | str, items: list[SourceItem], home: SourceItem | None,
                       autopilot: str | None = None, fence: tuple[FenceShape, ...] = (),
                       rally: tuple[SourceItem, ...] = (), roles: list[str] | None = None) -> Format:
    """Write ``items`` (home apart) by the name's suffix: QGC WPL 110, a QGroundControl plan, or KML for Google
    Earth (the route, the PoIs, which ``roles`` name, the fence and rally points); the format written."""
    path = Path(path)
    fmt = registry.writer(path.suffix)
    if fmt is None or fmt.write is None:
        raise ValueError(f"{path}: cannot write {path.suffix or 'a file without a suffix'}; "
                         f"expected {', '.join(WRITERS)}")
    from executive.mission.files.written import Written
    path.write_text(fmt.write(Written(items, home, autopilot, fence, rally, roles, name=path.stem)))
    return fmt


def document_as_json(doc: MissionDocument) -> dict[str, object]:
    """What ``bt-exec show --json`` prints: every item (or PoI) with where it came from."""
    out: dict[str, object] = {"file": str(doc.path) if doc.path else None, "format": doc.format,
                              "home": item_json(doc.home) if doc.home else None}
    if doc.is_mission:
        out["items"] = [item_json(it) for it in doc.items or ()]
    out["pois"] = [{"where": p.where, "lat": p.lat, "lon": p.lon, "alt": p.alt, "hold_s": p.hold_s,
                    "name": p.name, "photo": p.photo} for p in doc.pois]
    out["fence"] = [{"where": s.where, "kind": s.kind, "inclusion": s.inclusion,
                     "vertices": [list(v) for v in s.vertices], "center": list(s.center) if s.center else None,
                     "radius_m": s.radius_m, "around_home": s.around_home} for s in doc.fence]
    out["rally"] = [item_json(r) for r in doc.rally]
    out["notes"] = list(doc.notes + doc.poi_notes)
    return out


def item_json(item: SourceItem) -> dict[str, object]:
    import math

    from executive.mavlink.names import command_name, frame_name

    def number(v: float) -> float | None:
        return None if math.isnan(v) else v
    p = item.params
    return {"where": item.where, "command": item.command, "name": command_name(item.command), "frame": item.frame,
            "frame_name": frame_name(item.frame), "lat": number(p[4]), "lon": number(p[5]), "alt": number(p[6]),
            "params": [number(v) for v in p[:4]], "autocontinue": item.autocontinue}
