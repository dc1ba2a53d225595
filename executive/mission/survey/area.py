"""Where a survey's polygon comes from: a KML or KMZ Polygon, a GeoJSON Polygon, a QGroundControl .plan's Survey
item (with its camera and grid settings), or an inline list in the mission."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.mission.types import check_poi_position
from executive.schema.yaml_source import SchemaError


@dataclass(frozen=True)
class Area:
    polygon: tuple[tuple[float, float], ...]  # (lat, lon) vertices, not closed
    where: str  # file:line (or JSON path) of the polygon
    settings: dict[str, Any] = field(default_factory=dict)  # a .plan Survey item's, as survey keys


def checked(polygon: list[tuple[float, float]], where: str) -> Area:
    if polygon and polygon[0] == polygon[-1]:
        polygon = polygon[:-1]  # a closed ring (KML, GeoJSON repeat the first vertex)
    polygon = [p for k, p in enumerate(polygon) if k == 0 or p != polygon[k - 1]]  # a vertex given twice over
    if len(polygon) < 3:
        raise SchemaError(where, f"a survey area needs at least 3 vertices, not {len(polygon)}")
    for number, (lat, lon) in enumerate(polygon, start=1):
        problem = check_poi_position(lat, lon)
        if problem:
            raise SchemaError(where, f"survey area vertex {number} ({lat}, {lon}): {problem}")
    crossing = self_crossing(polygon)
    if crossing is not None:
        a, b = crossing
        n = len(polygon)
        raise SchemaError(where, f"the survey area crosses itself: edge {a} (vertex {a} to {a % n + 1}) crosses "
                                 f"edge {b} (vertex {b} to {b % n + 1}); put its vertices in order around the area")
    return Area(tuple(polygon), where)


def self_crossing(polygon: list[tuple[float, float]]) -> tuple[int, int] | None:
    """The first two edges (1-based; edge k runs from vertex k to the next) of the ring ``polygon`` that cross or
    touch though they are not neighbours, or None. On the survey's plane (executive.mission.survey.grid), edges in
    order of their westmost end, each held only to those whose span east-west overlaps its own."""
    from executive.mission.survey.grid import to_plane
    lat0, lon0 = polygon[0]
    ring = [to_plane(lat, lon, lat0, lon0) for lat, lon in polygon]
    n = len(ring)
    edges = sorted((min(ring[k][0], ring[(k + 1) % n][0]), max(ring[k][0], ring[(k + 1) % n][0]), k)
                    for k in range(n))
    found: list[tuple[int, int]] = []
    for i, (_, east_i, k) in enumerate(edges):
        for west_j, _, m in edges[i + 1:]:
            if west_j > east_i:
                break
            if abs(k - m) in (1, n - 1):
                continue  # neighbours share a vertex
            if _touch((ring[k], ring[(k + 1) % n]), (ring[m], ring[(m + 1) % n])):
                found.append((min(k, m) + 1, max(k, m) + 1))
    return min(found) if found else None


def _touch(a: tuple[tuple[float, float], tuple[float, float]], b: tuple[tuple[float, float], tuple[float, float]]
           ) -> bool:
    """Whether segments a and b have a point in common (ends included, collinear overlaps too)."""
    def side(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float]) -> float:
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    def within(p: tuple[float, float], q: tuple[float, float], r: tuple[float, float]) -> bool:
        return min(p[0], q[0]) <= r[0] <= max(p[0], q[0]) and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    (p1, p2), (p3, p4) = a, b
    d1, d2, d3, d4 = side(p3, p4, p1), side(p3, p4, p2), side(p1, p2, p3), side(p1, p2, p4)
    if ((d1 > 0) != (d2 > 0) and d1 != 0 and d2 != 0) and ((d3 > 0) != (d4 > 0) and d3 != 0 and d4 != 0):
        return True
    return any(d == 0 and within(p, q, r) for d, p, q, r in ((d1, p3, p4, p1), (d2, p3, p4, p2),
                                                             (d3, p1, p2, p3), (d4, p1, p2, p4)))


def read_area(path: Path) -> Area:
    """The first polygon of ``path`` (raises SchemaError naming the file and line)."""
    from executive.mission.files import kml
    from executive.mission.files.geojson import read_polygons as geojson_polygons
    from executive.schema.json_source import load_json
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise SchemaError(f"{path}", f"cannot read the survey area: {exc.strerror or exc}") from None
    if data.startswith(kml.ZIP_MAGIC):
        import io
        import zipfile
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            names = [n for n in archive.namelist() if n.lower().endswith(".kml")]
            if not names:
                raise SchemaError(f"{path}", "a zip, but no .kml inside: a KMZ holds doc.kml")
            data = archive.read("doc.kml" if "doc.kml" in names else names[0])
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise SchemaError(f"{path}", "not UTF-8 text: a survey area is KML, GeoJSON or a .plan") from None
    if kml.is_kml(text):
        polygons = kml.read_polygons(path, text)
    else:
        doc = load_json(path, text)
        if isinstance(doc, dict) and doc.get("fileType") == "Plan":
            return _plan_survey(path, doc)
        polygons = geojson_polygons(path, text)
    if not polygons:
        raise SchemaError(f"{path}:1", "no Polygon: a survey area is a KML or GeoJSON Polygon, or a .plan's "
                                       "Survey item")
    polygon, where = polygons[0]
    return checked(polygon, where)


def _plan_survey(path: Path, doc: dict[str, Any]) -> Area:
    from executive.mission.survey.grid import Entry
    from executive.schema.json_source import where
    items = (doc.get("mission") or {}).get("items") or []
    survey = next((it for it in items if isinstance(it, dict) and it.get("type") == "ComplexItem"
                   and str(it.get("complexItemType", "")).lower() == "survey"), None)
    if survey is None:
        raise SchemaError(where(path, doc.get("mission") or doc, "mission.items"),
                          "no Survey item (complexItemType survey): nothing to take a survey area from")
    at = where(path, survey, "mission.items[survey]")
    polygon = survey.get("polygon")
    if not isinstance(polygon, list) or not all(isinstance(v, list) and len(v) >= 2 for v in polygon):
        raise SchemaError(at, "a Survey item's polygon must be [[lat, lon], ...]")
    area = checked([(float(v[0]), float(v[1])) for v in polygon], at)
    transect = survey.get("TransectStyleComplexItem") or {}
    calc = transect.get("CameraCalc") or {}
    settings: dict[str, Any] = {"angle_deg": float(survey.get("angle", 0.0)),
                                "entry": str(Entry.from_qgc(int(survey.get("entryLocation", 0)) % 4)),
                                "turnaround_m": float(transect.get("TurnAroundDistance", 0.0)),
                                "photos": "each_point" if transect.get("HoverAndCapture") else "distance",
                                "trigger_in_turnaround": bool(transect.get("CameraTriggerInTurnAround", True))}
    if "DistanceToSurface" in calc:
        settings["altitude_m"] = float(calc["DistanceToSurface"])
    if all(k in calc for k in ("SensorWidth", "SensorHeight", "ImageWidth", "ImageHeight", "FocalLength")):
        settings["camera"] = {"sensor_width_mm": float(calc["SensorWidth"]),
                              "sensor_height_mm": float(calc["SensorHeight"]),
                              "image_width_px": int(calc["ImageWidth"]), "image_height_px": int(calc["ImageHeight"]),
                              "focal_length_mm": float(calc["FocalLength"]),
                              "landscape": bool(calc.get("Landscape", True))}
        settings["front_overlap_pct"] = float(calc.get("FrontalOverlap", 70))
        settings["side_overlap_pct"] = float(calc.get("SideOverlap", 70))
    else:  # QGC's manual camera: the spacing and trigger distance themselves
        if "AdjustedFootprintSide" in calc:
            settings["spacing_m"] = float(calc["AdjustedFootprintSide"])
        if "AdjustedFootprintFrontal" in calc:
            settings["trigger_distance_m"] = float(calc["AdjustedFootprintFrontal"])
    return Area(area.polygon, at, settings)
