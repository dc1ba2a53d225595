"""KML and KMZ (Google Earth, and what most mapping tools export): Placemarks as PoIs.

A Placemark's Point is a PoI, a LineString's (or a gx:Track's) vertices are
PoIs in order, and a MultiGeometry gives each of its own. Coordinates are
``lon,lat[,alt]`` (KML's order); an altitude is kept, as metres above home,
only with ``altitudeMode`` ``relativeToGround`` (clampToGround, the default,
and absolute, above sea level, are not above home). The Placemark's ``name``
names its PoI, and ExtendedData ``alt``, ``hold_s`` and ``photo`` are kept as a
GeoJSON feature's properties are. A Polygon is an area with no order to fly:
it is refused, as in GeoJSON. A KMZ is a zip holding the KML (``doc.kml``, or
its first ``.kml``). Read with the standard library's expat, which fetches no
external entity; an error names the line.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from executive.mission.files.document import FileFormat, MissionDocument
from executive.mission.files.format import Content, Format
from executive.mission.files.written import Written
from executive.mission.types import Poi, check_poi_position
from executive.schema.yaml_source import Problems, SchemaError

ZIP_MAGIC = b"PK\x03\x04"
GEOMETRIES = ("Point", "LineString", "LinearRing", "Polygon", "Track")
DATA_KEYS = ("alt", "hold_s", "photo")
EXPORT_ROLE = "bt_exec_role"  # a `bt-exec plan -o FILE.kml`'s route, home, fence, rally: not PoIs (kml_export)


def is_kml(text: str) -> bool:
    head = text.lstrip()[:400]
    return head.startswith("<") and "<kml" in head


def read_kmz(path: Path, data: bytes) -> MissionDocument:
    import io
    import zipfile  # imported here: a check that reads no KMZ never loads it

    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            names = [n for n in archive.namelist() if n.lower().endswith(".kml")]
            if not names:
                raise SchemaError(f"{path}", "a zip, but no .kml inside: a KMZ holds doc.kml")
            name = "doc.kml" if "doc.kml" in names else names[0]
            inner = archive.read(name)
    except zipfile.BadZipFile as exc:
        raise SchemaError(f"{path}", f"not a valid KMZ (zip): {exc}") from None
    try:
        text = inner.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SchemaError(f"{path}!{name}", f"not UTF-8 text: {exc}") from None
    return read(path, text, where_prefix=f"{path}!{name}")


@dataclass
class _Geometry:
    kind: str
    line: int
    coordinates: list[tuple[str, int]] = field(default_factory=list)  # (text, its first line)
    altitude_mode: str = "clampToGround"


@dataclass
class _Placemark:
    line: int
    name: str | None = None
    data: dict[str, tuple[str, int]] = field(default_factory=dict)
    geometries: list[_Geometry] = field(default_factory=list)


def read(path: Path, text: str, where_prefix: str | None = None) -> MissionDocument:
    at = where_prefix or f"{path}"
    placemarks = _parse(text, at)
    pois: list[Poi] = []
    errors: list[SchemaError] = []
    notes: list[str] = []
    exported = [m for m in placemarks if EXPORT_ROLE in m.data]
    if exported:
        notes.append(f"{at}: a bt-exec plan's KML: its PoIs read; its route, home, fence zones and rally points "
                     f"({len(exported)} Placemarks) left out")
    for mark in placemarks:
        if mark in exported:
            continue
        try:
            pois += _pois(mark, at, notes)
        except SchemaError as exc:
            errors.append(exc)
    if errors:
        raise Problems(errors)
    if not pois:
        raise SchemaError(f"{at}:1", "no Placemark with a Point, LineString or gx:Track: no PoIs")
    return MissionDocument(path, FileFormat.KML, tuple(pois), notes=tuple(dict.fromkeys(notes)))


def _parse(text: str, at: str) -> list[_Placemark]:
    from xml.parsers import expat  # imported here: a check that reads no KML never loads it

    parser = expat.ParserCreate(namespace_separator=" ")
    marks: list[_Placemark] = []
    stack: list[str] = []
    chars: list[str] = []
    chars_line = [0]
    data_name: list[str | None] = [None]

    def local(name: str) -> str:
        return name.rsplit(" ", 1)[-1]

    def start(name: str, attrs: dict[str, str]) -> None:
        tag = local(name)
        stack.append(tag)
        chars.clear()
        chars_line[0] = parser.CurrentLineNumber
        if tag == "Placemark":
            marks.append(_Placemark(parser.CurrentLineNumber))
        elif marks and "Placemark" in stack and tag in GEOMETRIES:
            if tag == "LinearRing" and "Polygon" in stack:
                return  # a ring of the Polygon: its outer one is the Polygon's coordinates
            marks[-1].geometries.append(_Geometry(tag, parser.CurrentLineNumber))
        elif tag == "Data":
            data_name[0] = attrs.get("name")

    def end(name: str) -> None:
        tag = local(name)
        raw = "".join(chars)
        body = raw.strip()
        mark = marks[-1] if marks and "Placemark" in stack else None
        if mark is not None:
            geometry = mark.geometries[-1] if mark.geometries else None
            if tag == "name" and stack[-2:-1] == ["Placemark"]:
                mark.name = body or None
            elif tag == "coordinates" and geometry is not None and geometry.kind == "Polygon":
                if "outerBoundaryIs" in stack and not geometry.coordinates:
                    geometry.coordinates.append((raw, chars_line[0]))
            elif tag in ("coordinates", "coord") and geometry is not None:
                geometry.coordinates.append((body.replace(" ", ",") if tag == "coord" else raw, chars_line[0]))
            elif tag == "altitudeMode" and geometry is not None:
                geometry.altitude_mode = body
            elif tag == "value" and data_name[0] in DATA_KEYS + (EXPORT_ROLE,):
                mark.data[str(data_name[0])] = (body, chars_line[0])
        stack.pop()
        chars.clear()

    def text_of(data: str) -> None:
        if not chars:
            chars_line[0] = parser.CurrentLineNumber
        chars.append(data)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = text_of
    try:
        parser.Parse(text, True)
    except expat.ExpatError as exc:
        raise SchemaError(f"{at}:{exc.lineno}:{exc.offset + 1}",
                          f"not valid KML (XML): {expat.ErrorString(exc.code)}") from None
    return marks


def _pois(mark: _Placemark, at: str, notes: list[str]) -> list[Poi]:
    extra = _extended_data(mark, at)
    out: list[Poi] = []
    positions = []
    for geometry in mark.geometries:
        where = f"{at}:{geometry.line}"
        if geometry.kind in ("Polygon", "LinearRing"):
            raise SchemaError(where, f"{geometry.kind}: PoIs are Points or a LineString's vertices; an area has "
                                     f"no order to fly")
        for body, line in geometry.coordinates:
            positions += [(p, geometry) for p in _positions(body, line, at)]
    for n, ((lon, lat, alt, line), geometry) in enumerate(positions):
        problem = check_poi_position(lat, lon)
        if problem:
            raise SchemaError(f"{at}:{line}", f"lon,lat {lon:g},{lat:g}: {problem}")
        kept_alt = _number(extra.get("alt"))
        if kept_alt is None and alt is not None:
            if geometry.altitude_mode == "relativeToGround":
                kept_alt = alt
            elif alt != 0.0:
                notes.append(f"{at}:{line}: altitude {alt:g} m ({geometry.altitude_mode}) is not above home: "
                             f"not kept (altitudeMode relativeToGround, or ExtendedData alt, is)")
        label = mark.name if len(positions) == 1 else (f"{mark.name} {n + 1}" if mark.name else None)
        photo = extra.get("photo")
        out.append(Poi(lat, lon, photo if isinstance(photo, bool) else None, kept_alt,
                       _number(extra.get("hold_s")), label, where=f"{at}:{line}"))
    return out


def _positions(body: str, line: int, at: str) -> list[tuple[float, float, float | None, int]]:
    """``lon,lat[,alt]`` tuples separated by white space, each with its line."""
    out = []
    here = line
    for row in body.splitlines() or [""]:
        for token in row.split():
            parts = token.split(",")
            try:
                values = [float(v) for v in parts]
            except ValueError:
                values = []
            if len(values) not in (2, 3):
                raise SchemaError(f"{at}:{here}", f"coordinates {token!r}: expected lon,lat or lon,lat,alt")
            out.append((values[0], values[1], values[2] if len(values) == 3 else None, here))
        here += 1
    return out


def _number(value: float | bool | None) -> float | None:
    return None if value is None or isinstance(value, bool) else float(value)


def _extended_data(mark: _Placemark, at: str) -> dict[str, float | bool]:
    out: dict[str, float | bool] = {}
    for key, (value, line) in mark.data.items():
        if key == EXPORT_ROLE:
            continue
        if key == "photo":
            if value.lower() not in ("true", "false", "1", "0"):
                raise SchemaError(f"{at}:{line}", f"ExtendedData photo {value!r}: expected true or false")
            out[key] = value.lower() in ("true", "1")
            continue
        try:
            out[key] = float(value)
        except ValueError:
            raise SchemaError(f"{at}:{line}", f"ExtendedData {key} {value!r}: expected a number") from None
    return out


def read_polygons(path: Path, text: str) -> list[tuple[list[tuple[float, float]], str]]:
    """Each Placemark Polygon's outer ring as (lat, lon) vertices, with where it is (file:line), in order."""
    at = f"{path}"
    out = []
    for mark in _parse(text, at):
        for geometry in mark.geometries:
            if geometry.kind == "Polygon" and geometry.coordinates:
                body, line = geometry.coordinates[0]
                out.append(([(lat, lon) for lon, lat, _, _ in _positions(body, line, at)], f"{at}:{geometry.line}"))
    return out


def _sniff(content: Content) -> bool:
    return is_kml(content.text) if content.text is not None else content.data.startswith(ZIP_MAGIC)


def _read(content: Content) -> MissionDocument:
    return read(content.path, content.text) if content.text is not None else read_kmz(content.path, content.data)


def _write(w: Written) -> str:
    from executive.mission.files.kml_export import write  # xml.etree: only for `bt-exec plan -o FILE.kml`
    return write(w.items, w.home, w.roles, w.fence, w.rally, name=w.name)


FORMAT = Format(FileFormat.KML, "KML or KMZ (Google Earth): Placemarks' Points, LineStrings and gx:Tracks", _read,
                suffixes=(".kml", ".kmz"), binary=True, sniff=_sniff, write=_write, writes=(".kml",),
                title="a KML file", keeps_fence=True)
