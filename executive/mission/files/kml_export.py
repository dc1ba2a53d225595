"""A planned mission as KML, to review in Google Earth: the route, each PoI, the fence zones and rally points.

- the route: one LineString through every located item in flight order, from home, at each item's altitude
  above home (``altitudeMode`` ``relativeToGround``, ``extrude`` so Google Earth draws it to the ground); an
  item at 0/0 (the autopilot's "here") is where the vehicle is, and the final RTL comes back down at home;
- each PoI: a Placemark Point (named ``PoI N``) at its altitude above home;
- the fence: each zone a Polygon on the ground (a circle as a 72-sided polygon, KML having no circle), red for
  exclusion, green for inclusion; each rally point a Point.

Everything but the PoIs carries ExtendedData ``bt_exec_role`` (route, home, fence, rally), which the KML reader
leaves out: read back, the file gives its PoIs. Written with the standard library's ElementTree.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mission.fence import EARTH_RADIUS_M, FenceShape
from executive.mission.files.document import SourceItem

KML_NS = "http://www.opengis.net/kml/2.2"
ROLE_KEY = "bt_exec_role"  # ExtendedData of what is not a PoI (the reader skips these)
NOT_POIS = ("route", "home", "fence", "rally")
CIRCLE_SIDES = 72
POI_ROLE = re.compile(r"^(PoI \d+(?: '.*?')?)(?:: (.*))?$")  # a plan's role of a PoI: "PoI 3 'tower': where"
STYLES = {"route": ("ff0000ff", None), "poi": ("ffff7f00", None), "inclusion": ("ff00aa00", "3300aa00"),
          "exclusion": ("ff0000ff", "550000ff"), "rally": ("ff00aa00", None), "home": ("ff000000", None)}


def _coords(points: Sequence[tuple[float, float, float]]) -> str:
    return " ".join(f"{lon:.7f},{lat:.7f},{alt:g}" for lat, lon, alt in points)


def _placemark(parent: ET.Element, name: str, style: str, role: str | None, description: str = "") -> ET.Element:
    mark = ET.SubElement(parent, "Placemark")
    ET.SubElement(mark, "name").text = name
    if description:
        ET.SubElement(mark, "description").text = description
    ET.SubElement(mark, "styleUrl").text = f"#{style}"
    if role is not None:
        data = ET.SubElement(ET.SubElement(mark, "ExtendedData"), "Data", name=ROLE_KEY)
        ET.SubElement(data, "value").text = role
    return mark


def _point(mark: ET.Element, lat: float, lon: float, alt: float, relative: bool = True) -> None:
    point = ET.SubElement(mark, "Point")
    ET.SubElement(point, "altitudeMode").text = "relativeToGround" if relative else "clampToGround"
    ET.SubElement(point, "coordinates").text = _coords([(lat, lon, alt)])


def circle(center: tuple[float, float], radius_m: float) -> list[tuple[float, float]]:
    """A circle's outline as (lat, lon) vertices, closed."""
    lat0, lon0 = center
    out = []
    for k in range(CIRCLE_SIDES + 1):
        a = 2 * math.pi * k / CIRCLE_SIDES
        north, east = radius_m * math.cos(a), radius_m * math.sin(a)
        out.append((lat0 + math.degrees(north / EARTH_RADIUS_M),
                    lon0 + math.degrees(east / (EARTH_RADIUS_M * math.cos(math.radians(lat0))))))
    return out


def route_points(items: Sequence[SourceItem], home: SourceItem | None) -> list[tuple[float, float, float]]:
    """(lat, lon, metres above home) of each located item in order, from home; RTL ends at home, on the ground."""
    base = (home.lat, home.lon) if home is not None else None
    out: list[tuple[float, float, float]] = [(base[0], base[1], 0.0)] if base else []
    for item in items:
        if item.command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH and base:
            if out:
                out.append((base[0], base[1], out[-1][2]))
            out.append((base[0], base[1], 0.0))
            continue
        if not item.located:
            continue
        at = (out[-1][0], out[-1][1]) if item.here and out else (item.lat, item.lon)
        if item.here and not out:
            continue
        land = item.command == mavlink.MAV_CMD_NAV_LAND
        if land and out:
            out.append((at[0], at[1], out[-1][2]))
        out.append((at[0], at[1], 0.0 if land else item.alt))
    return out


def write(items: Sequence[SourceItem], home: SourceItem | None, roles: Sequence[str] | None = None,
          fence: Sequence[FenceShape] = (), rally: Sequence[SourceItem] = (), name: str = "bt-exec plan") -> str:
    """The KML text. ``roles``, one per item as ``bt-exec plan`` gives them, name the PoIs (``PoI N: where``);
    without a PoI among them, each waypoint is one."""
    root = ET.Element("kml", xmlns=KML_NS)
    doc = ET.SubElement(root, "Document")
    ET.SubElement(doc, "name").text = name
    for style, (colour, fill) in STYLES.items():
        el = ET.SubElement(doc, "Style", id=style)
        line_style = ET.SubElement(el, "LineStyle")
        ET.SubElement(line_style, "color").text = colour
        ET.SubElement(line_style, "width").text = "3" if style == "route" else "2"
        if fill:
            ET.SubElement(ET.SubElement(el, "PolyStyle"), "color").text = fill
        else:
            ET.SubElement(ET.SubElement(el, "IconStyle"), "color").text = colour
    if home is not None:
        _point(_placemark(doc, "home", "home", "home"), home.lat, home.lon, 0.0)
    path = route_points(items, home)
    if len(path) >= 2:
        line = ET.SubElement(_placemark(doc, "route", "route", "route", "the planned flight, in order"),
                             "LineString")
        ET.SubElement(line, "extrude").text = "1"
        ET.SubElement(line, "tessellate").text = "0"
        ET.SubElement(line, "altitudeMode").text = "relativeToGround"
        ET.SubElement(line, "coordinates").text = _coords(path)
    folder = ET.SubElement(doc, "Folder")
    ET.SubElement(folder, "name").text = "PoIs"
    named = [(n, POI_ROLE.match(role)) for n, role in enumerate(roles or ())]
    pois = [(n, m.group(1), m.group(2) or "") for n, m in named if m is not None and n < len(items)]
    if not pois:  # a mission file's items: each waypoint stands for a PoI
        pois = [(n, f"PoI {k}", it.where) for k, (n, it) in enumerate(
            ((n, it) for n, it in enumerate(items) if it.command == mavlink.MAV_CMD_NAV_WAYPOINT and it.located
             and not it.here), start=1)]
    for n, label, where in pois:
        item = items[n]
        _point(_placemark(folder, label, "poi", None, where), item.lat, item.lon, item.alt)
    zones = ET.SubElement(doc, "Folder")
    ET.SubElement(zones, "name").text = "fence and rally points"
    for shape in fence:
        centre = shape.center or ((home.lat, home.lon) if home is not None else None)
        ring = list(shape.vertices) + list(shape.vertices[:1]) if shape.kind == "polygon" else (
            circle(centre, shape.radius_m) if centre is not None else [])
        if not ring:
            continue
        mark = _placemark(zones, shape.label, "inclusion" if shape.inclusion else "exclusion",
                          "fence", shape.where)
        polygon = ET.SubElement(mark, "Polygon")
        ET.SubElement(polygon, "altitudeMode").text = "clampToGround"
        boundary = ET.SubElement(ET.SubElement(polygon, "outerBoundaryIs"), "LinearRing")
        ET.SubElement(boundary, "coordinates").text = _coords([(lat, lon, 0.0) for lat, lon in ring])
    for n, point in enumerate(rally, start=1):
        _point(_placemark(zones, f"rally point {n}", "rally", "rally", point.where), point.lat, point.lon, point.alt)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
