"""A bare area (a KML/KMZ or GeoJSON Polygon and nothing to fly in order) for `show` and `plan`.

``show`` describes it: its vertices, its area and its perimeter. ``plan`` (``executive.cli.plan``) previews the
survey grid a mission would fly over it (``pois: {survey: {area: {file: ...}}}``), with the survey keys given by
``--survey KEY=VALUE`` over preview defaults that it says (40 m, transects 20 m apart, no photos: no camera is
known).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from executive.mission.survey import SURVEY_PORTS
from executive.mission.survey.area import Area, read_area
from executive.schema.ports import PortError
from executive.schema.yaml_source import Problems, SchemaError
from executive.tree.outcome import EXIT_COMPLETED

AREA_REFUSAL = "has no order to fly"  # what the KML and GeoJSON readers say of a Polygon given as PoIs
# A preview needs an altitude and a spacing (or a camera, which a bare area does not give): these, said.
PREVIEW_DEFAULTS = {"altitude_m": 40.0, "spacing_m": 20.0, "photos": "none"}


def area_instead(path: Path, problems: Problems | None = None) -> Area | None:
    """The area of ``path`` where it is a bare area: a KML/KMZ or GeoJSON file whose only refusal as PoIs was
    its Polygon (``problems``, if it was read as PoIs already); None for anything else."""
    if path.suffix.lower() in (".yaml", ".yml"):
        return None
    if problems is not None and not all(AREA_REFUSAL in e.message for e in problems.errors):
        return None
    try:
        return read_area(path)
    except (SchemaError, ValueError):
        return None


def is_area_file(path: Path) -> bool:
    """A file that is no mission YAML but a bare area (for `plan`)."""
    if path.suffix.lower() in (".yaml", ".yml") or not path.is_file():
        return False
    from executive.mission.files import read_mission_file
    try:
        read_mission_file(path)
    except Problems as exc:
        return area_instead(path, exc) is not None
    return False


def measure(area: Area) -> dict[str, Any]:
    """Vertices, area (m², on a flat projection around the first vertex) and perimeter (m) of ``area``."""
    from executive.mission.fence import local_xy
    from executive.mission.survey.grid import sphere_distance_m
    ring = list(area.polygon)
    xy = [local_xy(lat, lon, *ring[0]) for lat, lon in ring]
    twice = sum(x1 * y2 - x2 * y1 for (x1, y1), (x2, y2) in zip(xy, xy[1:] + xy[:1]))
    perimeter = sum(sphere_distance_m(a, b) for a, b in zip(ring, ring[1:] + ring[:1]))
    return {"where": area.where, "vertices": [list(v) for v in ring], "area_m2": round(abs(twice) / 2, 1),
            "perimeter_m": round(perimeter, 1)}


def show_area(path: Path, area: Area, as_json: bool) -> int:
    shown = measure(area)
    hint = (f"an area, not PoIs: fly it as a survey (pois: {{survey: {{area: {{file: {path.name}}}, altitude_m: "
            f"..., camera: {{...}} or spacing_m: ...}}}}); bt-exec plan {path} previews the grid")
    if as_json:
        print(json.dumps({"file": str(path), "format": "area", "area": shown, "notes": [hint]}))
        return EXIT_COMPLETED
    print(f"{path}: area of {len(shown['vertices'])} vertices, {shown['area_m2']:,.0f} m² "
          f"({shown['area_m2'] / 10000:.2f} ha), perimeter {shown['perimeter_m']:,.0f} m  ({area.where})")
    for n, (lat, lon) in enumerate(shown["vertices"], start=1):
        print(f"  {n:3d}  {lat:.7f} {lon:.7f}")
    print(f"note: {hint}")
    return EXIT_COMPLETED


def survey_values(given: list[str], area: Area) -> tuple[dict[str, Any], list[str]]:
    """The survey keys for a preview: the area's own (a .plan's), ``--survey KEY=VALUE`` over them, and the
    preview defaults for what is still missing; and the defaults taken (raises ValueError for a bad one)."""
    ports = {p.name: p for p in SURVEY_PORTS}
    raw: dict[str, Any] = dict(area.settings)
    for entry in given:
        key, sep, text = entry.partition("=")
        key = key.strip()
        if not sep or key not in ports:
            raise ValueError(f"--survey {entry!r}: expected KEY=VALUE, KEY one of {', '.join(ports)}")
        raw[key] = text.strip()
    values: dict[str, Any] = {}
    for name, port in ports.items():
        value: Any = raw.get(name)
        if isinstance(value, str) and port.type in (int, float):
            try:
                value = port.type(value)
            except ValueError:
                raise ValueError(f"--survey {name}: {port.expected()}, not {value!r}") from None
        elif isinstance(value, str) and port.type is bool:
            value = {"true": True, "false": False}.get(value.lower(), value)
        try:
            values[name] = port.check(value) if value is not None else port.default
        except PortError as exc:
            raise ValueError(f"--survey {exc}") from None
    taken = []
    camera = area.settings.get("camera")
    for name, default in PREVIEW_DEFAULTS.items():
        if name in raw or (camera is not None and name in ("spacing_m", "photos")):
            continue
        values[name] = default
        taken.append(f"{name} {default:g}" if isinstance(default, float) else f"{name} {default}")
    return values, taken
