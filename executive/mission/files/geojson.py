"""GeoJSON (RFC 7946) PoIs: Point and MultiPoint features, and the vertices of a LineString in order.

Coordinates are [lon, lat] (GeoJSON's order). A feature's ``name``, ``alt``
(metres above home), ``hold_s`` and ``photo`` properties are kept; a third
coordinate is a height above the WGS84 ellipsoid, not above home, and is not used.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from executive.mission.files.document import FileFormat, MissionDocument
from executive.mission.files.format import Content, Format
from executive.mission.types import Poi, check_poi_position
from executive.schema.json_source import load_json, where
from executive.schema.yaml_source import Problems, SchemaError

GEOMETRIES = ("Point", "MultiPoint", "LineString", "MultiLineString")
TYPES = ("FeatureCollection", "Feature", "GeometryCollection", *GEOMETRIES, "Polygon", "MultiPolygon")


def is_geojson(doc: Any) -> bool:
    return isinstance(doc, dict) and doc.get("type") in TYPES


def read(path: Path, text: str, doc: Any | None = None) -> MissionDocument:
    if doc is None:
        doc = load_json(path, text)
    if not is_geojson(doc):
        raise SchemaError(where(path, doc, "top level"), f"not GeoJSON: expected a \"type\" of {', '.join(TYPES)}")
    pois: list[Poi] = []
    errors: list[SchemaError] = []
    notes: list[str] = []
    for geometry, props, json_path in _geometries(path, doc, "$"):
        at = where(path, geometry, json_path)
        try:
            pois += _points(geometry, props, at, notes)
        except SchemaError as exc:
            errors.append(exc)
    if errors:
        raise Problems(errors)
    return MissionDocument(path, FileFormat.GEOJSON, tuple(pois), notes=tuple(dict.fromkeys(notes)))


def _geometries(path: Path, node: Any, json_path: str) -> list[tuple[Any, dict[str, Any], str]]:
    kind = node.get("type") if isinstance(node, dict) else None
    for key, of in (("features", "FeatureCollection"), ("geometries", "GeometryCollection")):
        if kind == of:
            members = node.get(key, [])
            if not isinstance(members, list):
                raise SchemaError(where(path, node, json_path), f"a {of}'s {key} must be a list")
            out = []
            for i, member in enumerate(members):
                out += _geometries(path, member, f"{json_path}.{key}[{i}]")
            return out
    if kind == "Feature":
        props = node.get("properties") or {}
        geometry = node.get("geometry")
        if geometry is None:
            return []
        return [(g, props if isinstance(props, dict) else {}, p)
                for g, _, p in _geometries(path, geometry, f"{json_path}.geometry")]
    return [(node, {}, json_path)]


def _points(geometry: Any, props: dict[str, Any], at: str, notes: list[str]) -> list[Poi]:
    kind = geometry.get("type") if isinstance(geometry, dict) else None
    if kind not in GEOMETRIES:
        raise SchemaError(at, f"{kind} geometry: PoIs are Point, MultiPoint or LineString vertices; "
                              f"an area ({kind}) has no order to fly")
    coords = geometry.get("coordinates")
    if kind == "Point":
        coords = [coords]
    elif kind == "MultiLineString" and isinstance(coords, list):
        coords = [c for line in coords if isinstance(line, list) for c in line]
    if not isinstance(coords, list):
        raise SchemaError(at, f"{kind} coordinates must be a list of [lon, lat] positions")
    name, alt, hold, photo = (props.get(k) for k in ("name", "alt", "hold_s", "photo"))
    for key, value in (("alt", alt), ("hold_s", hold)):
        if value is not None and (not isinstance(value, (int, float)) or isinstance(value, bool)):
            raise SchemaError(at, f"property {key} {value!r} must be a number")
    if photo is not None and not isinstance(photo, bool):
        raise SchemaError(at, f"property photo {photo!r} must be true or false")
    out = []
    for k, c in enumerate(coords):
        if (not isinstance(c, list) or len(c) < 2 or
                not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in c)):
            raise SchemaError(at, f"position {k}: expected [lon, lat] numbers, got {c!r}")
        if len(c) > 2:
            notes.append(f"{at}: the third coordinate (height above the ellipsoid) is not used; "
                         f"give alt (metres above home) as a property")
        lon, lat = float(c[0]), float(c[1])
        problem = check_poi_position(lat, lon)
        if problem:
            raise SchemaError(at, f"position {k} [lon, lat] = {c[:2]}: {problem}")
        label = name if isinstance(name, str) and len(coords) == 1 else (
            f"{name} {k + 1}" if isinstance(name, str) else None)
        out.append(Poi(lat, lon, photo, float(alt) if alt is not None else None,
                       float(hold) if hold is not None else None, label, where=at))
    return out


def read_polygons(path: Path, text: str) -> list[tuple[list[tuple[float, float]], str]]:
    """Each Polygon's (and MultiPolygon's) outer ring as (lat, lon) vertices, with where it is, in order."""
    doc = load_json(path, text)
    if not is_geojson(doc):
        raise SchemaError(where(path, doc, "top level"), f"not GeoJSON: expected a \"type\" of {', '.join(TYPES)}")
    out = []
    for geometry, _, json_path in _geometries(path, doc, "$"):
        kind = geometry.get("type") if isinstance(geometry, dict) else None
        coords = geometry.get("coordinates") if kind in ("Polygon", "MultiPolygon") else None
        rings = [coords[0]] if kind == "Polygon" and coords else [p[0] for p in coords or [] if p]
        for ring in rings:
            at = where(path, geometry, json_path)
            if not isinstance(ring, list) or not all(isinstance(c, list) and len(c) >= 2 and all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in c[:2]) for c in ring):
                raise SchemaError(at, f"{kind} ring: expected [[lon, lat], ...] positions")
            out.append(([(float(c[1]), float(c[0])) for c in ring], at))
    return out


def _read(content: Content) -> MissionDocument:
    assert content.text is not None
    return read(content.path, content.text, content.json())


FORMAT = Format(FileFormat.GEOJSON, "GeoJSON Point, MultiPoint and LineString features", _read,
                suffixes=(".geojson", ".json"), json=True, told_by='GeoJSON ("type": "FeatureCollection", ...)',
                sniff=lambda c: is_geojson(c.json()), title="a GeoJSON file")
