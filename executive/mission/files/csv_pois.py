"""PoIs in CSV, as a spreadsheet or a GIS exports them: a header row naming ``lat`` and ``lon`` columns,
and optionally ``alt`` (metres above home), ``name``, ``hold_s`` and ``photo``.

The delimiter is the header's: ``,``, ``;`` or a tab. With ``;`` or a tab, numbers may use a decimal comma, as
spreadsheets in Brazil (and much of Europe) write them: ``-30,0724;-51,1200``, ``1.250,5`` (a point groups
thousands). Once a file writes one decimal comma, a number whose point could group thousands (``1.234``: 1.234,
or 1234?) is refused as ambiguous, with its line; ``-30.0733`` is read as it is.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from executive.mission.files.document import FileFormat, MissionDocument
from executive.mission.files.format import Content, Format
from executive.mission.types import Poi, check_poi_position
from executive.schema.yaml_source import Problems, SchemaError

# Header names GIS tools write for the same column.
ALIASES = {"latitude": "lat", "y": "lat", "longitude": "lon", "lng": "lon", "long": "lon", "x": "lon",
           "altitude": "alt", "alt_m": "alt", "hold": "hold_s", "label": "name"}
COLUMNS = ("lat", "lon", "alt", "name", "hold_s", "photo")
EXPECTED = "a header row with lat and lon columns (and optionally alt, name, hold_s, photo)"
NUMBERS = ("lat", "lon", "alt", "hold_s")
DECIMAL_COMMA = re.compile(r"^[+-]?(\d+|\d{1,3}(\.\d{3})+),\d+$")  # -30,0724 or 1.250,5
THOUSANDS = re.compile(r"^[+-]?\d{1,3}(\.\d{3})+$")  # 1.234: a decimal point, or a thousands separator?


def read(path: Path, text: str) -> MissionDocument:
    """Raises :class:`Problems` with one error per bad row."""
    import csv  # imported here: a check that reads no CSV never loads it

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
    rows: list[tuple[str, dict[str, str]]] = []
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
        rows.append((where, dict(zip(header, (f.strip() for f in fields)))))
    comma_at = _first_decimal_comma(rows) if delimiter != "," else None
    if comma_at is not None:
        notes.append(f"{path}: numbers read with decimal commas (as {comma_at[1]!r} at {comma_at[0]})")
    pois = []
    for where, row in rows:
        try:
            pois.append(_poi(_with_points(row, comma_at) if comma_at else row, where))
        except ValueError as exc:
            errors.append(SchemaError(where, str(exc)))
    if errors:
        raise Problems(errors)
    return MissionDocument(path, FileFormat.CSV, tuple(pois), notes=tuple(notes))


def _first_decimal_comma(rows: list[tuple[str, dict[str, str]]]) -> tuple[str, str] | None:
    """(where, text) of the first number written with a decimal comma, or None."""
    for where, row in rows:
        for key in NUMBERS:
            text = row.get(key, "")
            if "," in text and DECIMAL_COMMA.match(text):
                return where, text
    return None


def _with_points(row: dict[str, str], comma_at: tuple[str, str]) -> dict[str, str]:
    """The row's numbers as Python reads them, in a file of decimal commas (raises ValueError for a number with a
    point alone, which could be a decimal point or a thousands separator)."""
    out = dict(row)
    for key in NUMBERS:
        text = row.get(key, "")
        if THOUSANDS.match(text):
            raise ValueError(f"{key} {text!r} is ambiguous: this file writes decimal commas ({comma_at[1]!r} at "
                             f"{comma_at[0]}), so is the point a decimal point or a thousands separator? Write "
                             f"{text.replace('.', ',')} for the decimal, or {text.replace('.', '')} for thousands")
        if DECIMAL_COMMA.match(text):
            out[key] = text.replace(".", "").replace(",", ".")
    return out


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


def has_header(text: str) -> bool:
    """The first row (comments apart) names a latitude column."""
    first = next((row.strip() for row in text.splitlines() if row.strip() and not row.strip().startswith("#")), "")
    header = [h.strip().lower() for h in first.replace(";", ",").replace("\t", ",").split(",")]
    return bool({"lat", "latitude", "y"} & set(header))


def _read(content: Content) -> MissionDocument:
    assert content.text is not None
    return read(content.path, content.text)


FORMAT = Format(FileFormat.CSV, "CSV with a header row: lat, lon and optionally alt, name, hold_s, photo", _read,
                suffixes=(".csv",), sniff=lambda c: c.text is not None and has_header(c.text), by_name=True,
                title="a CSV")
