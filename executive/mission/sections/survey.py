"""A mission's ``pois: {survey: {...}}``: the survey keys checked against their ports, the area read, the grid laid.

The keys are :data:`executive.mission.survey.SURVEY_PORTS` and a ``camera`` of
:data:`~executive.mission.survey.CAMERA_PORTS`; the area is ``{file: PATH}`` (a KML or KMZ Polygon, a
GeoJSON Polygon, or a .plan's Survey item, whose polygon, camera and grid settings are taken, the
mission's own keys over them) or an inline list of ``[lat, lon]`` vertices.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from executive.mission.pois import PoiSource
from executive.mission.survey import CAMERA_PORTS, SURVEY_PORTS, Survey
from executive.mission.survey.area import Area, checked, read_area
from executive.schema.checker import Checker
from executive.schema.ports import PortError
from executive.schema.yaml_source import Located, SchemaError

KEYS = {"area": "{file: PATH} (a KML/KMZ or GeoJSON Polygon, a .plan's Survey item) or [[lat, lon], ...]",
        "camera": "{" + ", ".join(p.name for p in CAMERA_PORTS) + "}",
        **{p.name: p.expected() for p in SURVEY_PORTS}}


def parse_survey(node: Located, mission_path: Path, checker: Checker) -> PoiSource | None:
    if not checker.mapping(node, "survey", KEYS, required=("area",)):
        return None
    before = len(checker.errors)
    area = _area(node.value["area"], mission_path, checker)
    if area is None:
        return None
    given = dict(area.settings)  # a .plan's, then the mission's keys over them
    locs: dict[str, Any] = dict.fromkeys(given, area.where)
    for key, value in node.value.items():
        if key not in ("area", "camera"):
            given[key], locs[key] = value.plain(), value.loc
    values = {}
    for port in SURVEY_PORTS:
        try:
            values[port.name] = port.check(given[port.name]) if given.get(port.name) is not None else port.default
        except PortError as exc:
            checker.error(locs.get(port.name, node.loc), f"survey {exc}")
    camera = _camera(node.value.get("camera"), given.get("camera"), area.where, checker)
    if len(checker.errors) != before:
        return None
    try:
        survey = replace(Survey.from_settings(area, values, camera),
                         altitude_where=str(locs.get("altitude_m", node.loc)))
    except ValueError as exc:
        checker.error(node.loc, str(exc))
        return None
    path = mission_path.parent / node.value["area"].value["file"].value if node.value["area"].is_map else None
    return PoiSource(path=path, survey=survey)


def _area(node: Located, mission_path: Path, checker: Checker) -> Area | None:
    if node.is_list:
        try:
            vertices = [(float(v.value[0].value), float(v.value[1].value)) for v in node.value
                        if v.is_list and len(v.value) == 2]
        except (TypeError, ValueError):
            vertices = []
        if len(vertices) != len(node.value):
            checker.error(node.loc, "survey area must be [[lat, lon], ...] numbers, or {file: PATH}")
            return None
        try:
            return checked(vertices, str(node.loc))
        except SchemaError as exc:
            checker.errors.append(exc)
            return None
    if not checker.mapping(node, "survey area", {"file": "a KML/KMZ, GeoJSON or .plan file, relative to the mission"},
                           required=("file",)):
        return None
    file_node = node.value["file"]
    if not isinstance(file_node.value, str):
        checker.error(file_node.loc, "survey area file must be a path string")
        return None
    path = mission_path.parent / file_node.value
    if not path.exists():
        checker.error(file_node.loc, f"survey area file {file_node.value} does not exist (looked for {path})")
        return None
    try:
        return read_area(path)
    except SchemaError as exc:
        checker.errors.append(exc)
        return None


def _camera(node: Located | None, from_file: dict[str, Any] | None, where: str,
            checker: Checker) -> dict[str, Any] | None:
    if node is None and from_file is None:
        return None
    given: dict[str, Any] = dict(from_file or {})
    locs: dict[str, Any] = dict.fromkeys(given, where)
    if node is not None:
        if not checker.mapping(node, "survey camera", {p.name: p.expected() for p in CAMERA_PORTS},
                               required=[p.name for p in CAMERA_PORTS if p.required and p.name not in given]):
            return None
        for key, value in node.value.items():
            given[key], locs[key] = value.plain(), value.loc
    out = {}
    for port in CAMERA_PORTS:
        try:
            out[port.name] = port.check(given[port.name]) if port.name in given else port.default
        except PortError as exc:
            checker.error(locs.get(port.name, where), f"survey camera {exc}")
    return out
