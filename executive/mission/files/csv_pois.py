"""PoIs in CSV, as a spreadsheet or a GIS exports them: a header row naming ``lat`` and ``lon`` columns,
and optionally ``alt`` (metres above home), ``name``, ``hold_s`` and ``photo``."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from executive.mission.files.document import FileFormat, MissionDocument
from executive.mission.types import Poi, check_poi_position
from executive.schema.yaml_source import Problems, SchemaError

# Header names GIS tools write for the same column.
ALIASES = {"latitude": "lat", "y": "lat", "longitude": "lon", "lng": "lon", "long": "lon", "x": "lon",
           "altitude": "alt", "alt_m": "alt", "hold": "hold_s", "label": "name"}
COLUMNS = ("lat", "lon", "alt", "name", "hold_s", "photo")
EXPECTED = "a header row with lat and lon columns (and optionally alt, name, hold_s, photo)"


def read(path: Path, text: str) -> MissionDocument:
    """Raises :class:`Problems` with one error per bad row."""
    lines = text.splitlines()
    header_at = next((i for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")), None)
    if header_at is None:
        raise SchemaError(f"{path}:1", f"no rows: expected {EXPECTED}")
    header_line = lines[header_at]
    delimiter = max(",;\t", key=header_line.count)
    line_no = header_at + 1
    try:
        names = next(csv.reader([header_line], delimiter=delimiter))
    except csv.Error as exc:
        raise SchemaError(f"{path}:{line_no}", f"not a CSV header: {exc}") from None
    header = [ALIASES.get(h.strip().lower(), h.strip().lower()) for h in names]
    if "lat" not in header or "lon" not in header:
        raise SchemaError(f"{path}:{line_no}", f"header {header_line.strip()!r} has no lat and lon columns; "
                                               f"expected {EXPECTED}")
    repeated = sorted({h for h in header if header.count(h) > 1 and h in COLUMNS})
    if repeated:
        raise SchemaError(f"{path}:{line_no}", f"column {repeated[0]!r} appears twice in the header")
    notes = []
    unknown = [h for h in header if h not in COLUMNS]
    if unknown:
        notes.append(f"{path}:{line_no}: columns {', '.join(map(repr, unknown))} are not used "
                     f"(known: {', '.join(COLUMNS)})")
    errors: list[SchemaError] = []
    pois = []
    for i in range(header_at + 1, len(lines)):
        raw = lines[i]
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        where = f"{path}:{i + 1}"
        try:
            fields = next(csv.reader([raw], delimiter=delimiter))
        except csv.Error as exc:
            errors.append(SchemaError(where, f"not a CSV row: {exc}"))
            continue
        if len(fields) != len(header):
            errors.append(SchemaError(where, f"{len(fields)} fields, the header has {len(header)}"))
            continue
        row = dict(zip(header, (f.strip() for f in fields)))
        try:
            pois.append(_poi(row, where))
        except ValueError as exc:
            errors.append(SchemaError(where, str(exc)))
    if errors:
        raise Problems(errors)
    return MissionDocument(path, FileFormat.CSV, tuple(pois), notes=tuple(notes))


def _number(row: dict[str, str], key: str) -> float | None:
    text = row.get(key, "")
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{key} {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{key} {text!r} is not a finite number")
    return value


def _poi(row: dict[str, str], where: str) -> Poi:
    lat, lon = _number(row, "lat"), _number(row, "lon")
    if lat is None or lon is None:
        raise ValueError("lat and lon must both be given")
    problem = check_poi_position(lat, lon)
    if problem:
        raise ValueError(problem)
    hold = _number(row, "hold_s")
    if hold is not None and hold < 0:
        raise ValueError(f"hold_s {hold:g} must not be negative")
    photo_text = row.get("photo", "").lower()
    if photo_text not in ("", "true", "false", "yes", "no", "1", "0"):
        raise ValueError(f"photo {row['photo']!r} must be true or false")
    photo = None if photo_text == "" else photo_text in ("true", "yes", "1")
    return Poi(lat, lon, photo, _number(row, "alt"), hold, row.get("name") or None, where=where)
