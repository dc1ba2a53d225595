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
from executive.mission.files import binary_poi, csv_pois, geojson, kml, qgc_plan, wpl
from executive.mission.files.document import FileFormat, MissionDocument, SourceItem, pois_from_items
from executive.mission.types import Poi
from executive.schema.encoding import other_encoding
from executive.schema.json_source import load_json
from executive.schema.yaml_source import Problems, SchemaError

FORMATS = {  # the formats a mission or --format can name
    FileFormat.AUTO: "decided by the file's content and name",
    FileFormat.FLOAT64: "binary .poi: little-endian float64 (lat, lon) pairs",
    FileFormat.FLOAT32: "binary .poi: little-endian float32 (lat, lon) pairs",
    FileFormat.CSV: "CSV with a header row: lat, lon and optionally alt, name, hold_s, photo",
    FileFormat.WPL: "QGC WPL 110 text (.waypoints, .txt) from Mission Planner, QGroundControl or MAVProxy",
    FileFormat.PLAN: "QGroundControl .plan JSON (and its older .mission JSON)",
    FileFormat.GEOJSON: "GeoJSON Point, MultiPoint and LineString features",
    FileFormat.KML: "KML or KMZ (Google Earth): Placemarks' Points, LineStrings and gx:Tracks",
}
MISSION_FORMATS = (FileFormat.WPL, FileFormat.PLAN)
# What a name suggests, when the content alone does not decide.
SUFFIXES = {".poi": FileFormat.FLOAT64, ".csv": FileFormat.CSV, ".waypoints": FileFormat.WPL, ".txt": FileFormat.WPL,
            ".plan": FileFormat.PLAN, ".mission": FileFormat.PLAN, ".geojson": FileFormat.GEOJSON,
            ".json": FileFormat.GEOJSON, ".kml": FileFormat.KML, ".kmz": FileFormat.KML}
log = logging.getLogger("bt_exec.files")
DUPLICATE_M = 0.01  # consecutive PoIs closer than this are one PoI (MISSION_ITEM_INT resolves about 1 cm)

__all__ = ["FORMATS", "MISSION_FORMATS", "FenceShape", "FileFormat", "MissionDocument", "SourceItem",
           "read_mission_file", "detect_format", "write_mission_file", "document_as_json", "item_json"]


def read_mission_file(path: Path | str, fmt: FileFormat | str = FileFormat.AUTO) -> MissionDocument:
    """Read ``path`` as ``fmt`` (or as what it is, for ``auto``); raises :class:`Problems`."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise Problems([SchemaError(f"{path}", f"cannot read: {exc.strerror or exc}")]) from None
    if fmt not in FORMATS:
        raise Problems([SchemaError(f"{path}", f"format {fmt!r} is not one of {', '.join(FORMATS)}")])
    fmt = FileFormat(fmt)
    try:
        doc = _read(path, data, fmt)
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


def _read(path: Path, data: bytes, fmt: FileFormat) -> MissionDocument:
    if not data:
        raise SchemaError(f"{path}", f"empty file; expected one of: {_formats_list()}")
    if data.startswith(kml.ZIP_MAGIC) and fmt in (FileFormat.AUTO, FileFormat.KML):
        return kml.read_kmz(path, data)
    text = _text(data)
    other = other_encoding(data) if text is None else None
    if other is not None:
        encoding, line = other
        raise SchemaError(f"{path}:{line}", f"text in {encoding}, not UTF-8: save it as UTF-8 (a spreadsheet's "
                                            f"\"CSV UTF-8\", a text editor's encoding UTF-8) and read it again")
    if fmt in binary_poi.LAYOUTS:
        if text is not None:
            raise SchemaError(f"{path}:1", f"is text ({detect_format(path, text, strict=False)}), not binary "
                                           f"{fmt} (lat, lon) pairs; set format: auto, or the format it is")
        return binary_poi.read(path, data, fmt)
    if fmt == FileFormat.AUTO:
        if text is None:
            return _binary(path, data)
        fmt = FileFormat(detect_format(path, text))
    elif text is None:
        raise SchemaError(f"{path}", f"is binary (not UTF-8 text), not {FORMATS[fmt]}")
    assert text is not None
    if fmt == FileFormat.WPL:
        return wpl.read(path, text)
    if fmt == FileFormat.CSV:
        return csv_pois.read(path, text)
    if fmt == FileFormat.KML:
        return kml.read(path, text)
    doc = load_json(path, text)
    if fmt == FileFormat.PLAN:
        return qgc_plan.read(path, text, doc)
    return geojson.read(path, text, doc)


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


def _binary(path: Path, data: bytes) -> MissionDocument:
    """float64 pairs, else float32 pairs; the error says why each failed."""
    reasons = []
    for fmt in (FileFormat.FLOAT64, FileFormat.FLOAT32):
        try:
            return binary_poi.read(path, data, fmt)
        except SchemaError as exc:
            reasons.append(f"as {fmt}: {exc.loc}: {exc.message}")
    raise SchemaError(f"{path}", "binary, but not a .poi file of (lat, lon) pairs; " + "; ".join(reasons))


def detect_format(path: Path, text: str, strict: bool = True) -> str:
    """The text format ``text`` is, by content first and then by name; raises :class:`SchemaError` if none."""
    stripped = text.lstrip()
    if wpl.is_wpl(text):
        return FileFormat.WPL
    if kml.is_kml(text):
        return FileFormat.KML
    if stripped.startswith(("{", "[")):
        if not strict:
            return "JSON"
        doc = load_json(path, text)
        if qgc_plan.is_plan(doc):
            return FileFormat.PLAN
        if geojson.is_geojson(doc):
            return FileFormat.GEOJSON
        raise SchemaError(f"{path}:1", 'JSON, but neither a QGroundControl plan ("fileType": "Plan") '
                                       'nor GeoJSON ("type": "FeatureCollection", ...)')
    if wpl.looks_like_headerless_rows(text):
        if not strict:
            return "QGC WPL rows without a header"
        line = 1 + next(i for i, row in enumerate(text.splitlines())
                        if row.strip() and not row.strip().startswith("#"))
        raise SchemaError(f"{path}:{line}", "rows of 12 numbers but no 'QGC WPL 110' header line; "
                                            "a QGC WPL file starts with the line QGC WPL 110")
    first = next((row.strip() for row in text.splitlines() if row.strip() and not row.strip().startswith("#")), "")
    fields = first.replace(",", " ").split()
    if len(fields) == 2 and all(wpl.is_number(f) for f in fields):
        if not strict:
            return "lat lon pairs without a header"
        raise SchemaError(f"{path}:1", "lat/lon pairs without a header: a MAVProxy fence or rally file, "
                                       "not a mission or PoI file (for PoIs as CSV, add the header line lat,lon)")
    header = [h.strip().lower() for h in first.replace(";", ",").replace("\t", ",").split(",")]
    if {"lat", "latitude", "y"} & set(header) or SUFFIXES.get(path.suffix.lower()) == FileFormat.CSV:
        return FileFormat.CSV
    if not strict:
        return "text in no known format"
    raise SchemaError(f"{path}:1", f"text in no format bt-exec reads (first line {first[:60]!r}); "
                                   f"expected one of: {_formats_list()}")


def _formats_list() -> str:
    return "; ".join(v for k, v in FORMATS.items() if k != FileFormat.AUTO)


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


WRITERS = {".waypoints": FileFormat.WPL, ".txt": FileFormat.WPL, ".plan": FileFormat.PLAN, ".kml": FileFormat.KML}


def write_mission_file(path: Path | str, items: list[SourceItem], home: SourceItem | None,
                       autopilot: str | None = None, fence: tuple[FenceShape, ...] = (),
                       rally: tuple[SourceItem, ...] = (), roles: list[str] | None = None) -> FileFormat:
    """Write ``items`` (home apart) as QGC WPL 110, a QGroundControl plan, or KML for Google Earth (the route,
    the PoIs, which ``roles`` name, the fence and rally points), by the name's suffix."""
    import json
    path = Path(path)
    fmt = WRITERS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"{path}: cannot write {path.suffix or 'a file without a suffix'}; "
                         f"expected {', '.join(WRITERS)}")
    if fmt == FileFormat.WPL:
        path.write_text(wpl.write(items, home))
    elif fmt == FileFormat.KML:
        from executive.mission.files import kml_export
        path.write_text(kml_export.write(items, home, roles, fence, rally, name=path.stem))
    else:
        path.write_text(json.dumps(qgc_plan.write(items, home, autopilot, fence, rally), indent=4) + "\n")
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
