"""QGroundControl's ``.plan`` JSON (and its older ``.mission`` JSON).

A plan holds ``mission.items`` (SimpleItems, and ComplexItems such as a
survey, whose generated SimpleItems QGC writes inside them under
``TransectStyleComplexItem.Items``), ``mission.plannedHomePosition``, the
``geoFence`` (v1: one ``polygon``; v2: ``polygons`` and ``circles``) and the
``rallyPoints``. A SimpleItem carries seven ``params`` (``null`` is NaN); the
older layout carries four params and a ``coordinate`` [lat, lon, alt]. QGC's
older ``.mission`` files have no ``fileType``: their ``items`` are at the top.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.registry import flavour_for
from executive.mission.fence import FenceShape
from executive.mission.files.document import FENCE_COMMANDS, FileFormat, MissionDocument, SourceItem
from executive.mission.files.format import Content, Format
from executive.mission.files.wpl import check_item
from executive.mission.files.written import Written
from executive.schema.json_source import load_json, where
from executive.schema.yaml_source import Problems, SchemaError


def is_plan(doc: Any) -> bool:
    return isinstance(doc, dict) and (doc.get("fileType") == "Plan" or
                                      ("items" in doc and ("groundStation" in doc or "firmwareType" in doc)))


def read(path: Path, text: str, doc: Any | None = None) -> MissionDocument:
    if doc is None:
        doc = load_json(path, text)
    if not is_plan(doc):
        raise SchemaError(where(path, doc, "top level"),
                          'not a QGroundControl plan: expected an object with "fileType": "Plan" and a "mission"')
    errors: list[SchemaError] = []
    if doc.get("fileType") == "Plan":
        mission = doc.get("mission")
        if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
            raise SchemaError(where(path, doc, "mission"), 'a plan needs "mission": {"items": [...], ...}')
        prefix, fence_node, rally_node = "mission.", doc.get("geoFence"), doc.get("rallyPoints")
    else:
        mission, prefix, fence_node, rally_node = doc, "", None, None
    if not isinstance(mission.get("items"), list):
        raise SchemaError(where(path, mission, f"{prefix}items"), "items must be a list of mission items")
    items: list[SourceItem] = []
    for i, node in enumerate(mission["items"]):
        try:
            items += _item(path, node, f"{prefix}items[{i}]")
        except SchemaError as exc:
            errors.append(exc)
    home = None
    try:
        home = _home(path, mission, prefix)
        fence = _fence(path, fence_node) if fence_node is not None else []
        rally = _rally(path, rally_node) if rally_node is not None else []
    except SchemaError as exc:
        errors.append(exc)
    if errors:
        raise Problems(errors)
    fmt = FileFormat.PLAN
    return MissionDocument(path, fmt, (), tuple(items), home, tuple(fence), tuple(rally))


def _item(path: Path, node: Any, json_path: str) -> list[SourceItem]:
    at = where(path, node, json_path)
    if not isinstance(node, dict):
        raise SchemaError(at, "a mission item must be an object")
    kind = node.get("type")
    if kind == "ComplexItem":
        inner = node.get("TransectStyleComplexItem", {}).get("Items") if isinstance(
            node.get("TransectStyleComplexItem"), dict) else None
        if not isinstance(inner, list):
            raise SchemaError(at, f"complex item {node.get('complexItemType')!r} holds no generated items "
                                  f"(TransectStyleComplexItem.Items); QGroundControl computes them when it loads "
                                  f"the plan: open it in QGroundControl and save it again")
        out = []
        for j, sub in enumerate(inner):
            out += _item(path, sub, f"{json_path}.TransectStyleComplexItem.Items[{j}]")
        return out
    if kind != "SimpleItem":
        raise SchemaError(at, f'item type {kind!r}: expected "SimpleItem" or "ComplexItem"')
    command, frame = node.get("command"), node.get("frame")
    if not isinstance(command, int) or (command not in mavlink.enums["MAV_CMD"] and command not in FENCE_COMMANDS):
        raise SchemaError(at, f"command {command!r} is not a MAV_CMD of MAVLink (common and ardupilotmega)")
    if not isinstance(frame, int) or frame not in mavlink.enums["MAV_FRAME"]:
        raise SchemaError(at, f"frame {frame!r} is not a MAV_FRAME")
    params = node.get("params")
    coordinate = node.get("coordinate")
    if isinstance(params, list) and len(params) == 4 and isinstance(coordinate, list) and len(coordinate) == 3:
        values = params + coordinate  # the older layout
    elif isinstance(params, list) and len(params) == 7:
        values = params
    else:
        raise SchemaError(at, "params must be 7 numbers (null for NaN), or 4 with a coordinate [lat, lon, alt]")
    floats = []
    for k, v in enumerate(values, start=1):
        if v is None:
            floats.append(math.nan)
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            floats.append(float(v))
        else:
            raise SchemaError(at, f"param{k} {v!r} is not a number or null")
    auto = node.get("autoContinue", True)
    if not isinstance(auto, bool):
        raise SchemaError(at, "autoContinue must be true or false")
    item = SourceItem(command, frame, tuple(floats), int(auto), at)  # type: ignore[arg-type]
    check_item(item)
    return [item]


def _home(path: Path, mission: dict[str, Any], prefix: str) -> SourceItem | None:
    home = mission.get("plannedHomePosition")
    if home is None:
        return None
    at = where(path, mission, f"{prefix}plannedHomePosition", key="plannedHomePosition")
    if (not isinstance(home, list) or len(home) != 3 or
            not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in home)):
        raise SchemaError(at, "plannedHomePosition must be [lat, lon, alt]")
    item = SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL,
                      (0.0, 0.0, 0.0, 0.0, float(home[0]), float(home[1]), float(home[2])), 1, at)
    check_item(item)
    return item


def _latlon(at: str, point: Any, what: str) -> tuple[float, float]:
    if (not isinstance(point, list) or len(point) < 2 or
            not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in point[:2])):
        raise SchemaError(at, f"{what} must be [lat, lon]")
    lat, lon = float(point[0]), float(point[1])
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise SchemaError(at, f"{what} ({lat}, {lon}) is no place on Earth")
    return lat, lon


def _fence(path: Path, node: Any) -> list[FenceShape]:
    at = where(path, node, "geoFence")
    if not isinstance(node, dict):
        raise SchemaError(at, "geoFence must be an object")
    shapes = []
    for key in ("polygon", "polygons", "circles"):
        if key in node and not isinstance(node[key], list):
            raise SchemaError(at, f"geoFence.{key} must be a list")
    if "polygon" in node:  # version 1: one inclusion polygon
        vertices = tuple(_latlon(at, p, "geoFence.polygon vertex") for p in node["polygon"])
        if vertices:
            shapes.append(FenceShape(True, vertices, where=at))
    for i, poly in enumerate(node.get("polygons", [])):
        pat = where(path, poly, f"geoFence.polygons[{i}]")
        if not isinstance(poly, dict) or not isinstance(poly.get("polygon"), list):
            raise SchemaError(pat, 'expected {"inclusion": true|false, "polygon": [[lat, lon], ...]}')
        vertices = tuple(_latlon(pat, p, "vertex") for p in poly["polygon"])
        if len(vertices) < 3:
            raise SchemaError(pat, f"a fence polygon needs at least 3 vertices, not {len(vertices)}")
        shapes.append(FenceShape(bool(poly.get("inclusion", True)), vertices, where=pat))
    for i, circle in enumerate(node.get("circles", [])):
        cat = where(path, circle, f"geoFence.circles[{i}]")
        inner = circle.get("circle") if isinstance(circle, dict) else None
        if not isinstance(inner, dict) or not isinstance(inner.get("radius"), (int, float)):
            raise SchemaError(cat, 'expected {"inclusion": …, "circle": {"center": [lat, lon], "radius": m}}')
        shapes.append(FenceShape(bool(circle.get("inclusion", True)), center=_latlon(cat, inner.get("center"),
                                 "circle center"), radius_m=float(inner["radius"]), where=cat))
    return shapes


def _rally(path: Path, node: Any) -> list[SourceItem]:
    at = where(path, node, "rallyPoints")
    if not isinstance(node, dict) or not isinstance(node.get("points", []), list):
        raise SchemaError(at, 'rallyPoints must be {"points": [[lat, lon, alt], ...]}')
    out = []
    for i, p in enumerate(node.get("points", [])):
        lat, lon = _latlon(at, p, f"rallyPoints.points[{i}]")
        alt = float(p[2]) if len(p) > 2 and isinstance(p[2], (int, float)) else 0.0
        out.append(SourceItem(mavlink.MAV_CMD_NAV_RALLY_POINT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                              (0.0, 0.0, 0.0, 0.0, lat, lon, alt), 1, f"{at}.points[{i}]"))
    return out


def write(items: list[SourceItem], home: SourceItem | None, autopilot: str | None,
          fence: tuple[FenceShape, ...] = (), rally: tuple[SourceItem, ...] = ()) -> dict[str, Any]:
    """The plan QGroundControl writes (fileType Plan, version 1; mission version 2; geoFence and rally v2)."""
    def number(v: float) -> float | None:
        return None if math.isnan(v) else v
    plan_items = [{"type": "SimpleItem", "command": it.command, "frame": it.frame, "doJumpId": n,
                   "autoContinue": bool(it.autocontinue), "params": [number(v) for v in it.params]}
                  for n, it in enumerate(items, start=1)]
    h = home.params[4:7] if home is not None else (0.0, 0.0, 0.0)
    firmware = flavour_for(autopilot).mav_autopilot  # firmwareType: MAV_AUTOPILOT
    return {
        "fileType": "Plan", "version": 1, "groundStation": "bt-exec",
        "mission": {"version": 2, "firmwareType": mavlink.MAV_AUTOPILOT_GENERIC if firmware is None else firmware,
                    "vehicleType": mavlink.MAV_TYPE_QUADROTOR, "cruiseSpeed": 15, "hoverSpeed": 5,
                    "plannedHomePosition": list(h), "items": plan_items},
        "geoFence": {"version": 2,
                     "polygons": [{"inclusion": s.inclusion, "version": 1, "polygon": [list(v) for v in s.vertices]}
                                  for s in fence if s.kind == "polygon"],
                     "circles": [{"inclusion": s.inclusion, "version": 1,
                                  "circle": {"center": list(s.center or ()), "radius": s.radius_m}}
                                 for s in fence if s.kind == "circle"]},
        "rallyPoints": {"version": 2, "points": [list(r.params[4:7]) for r in rally]},
    }


def _read(content: Content) -> MissionDocument:
    assert content.text is not None
    return read(content.path, content.text, content.json())


def _write(w: Written) -> str:
    import json
    return json.dumps(write(list(w.items), w.home, w.autopilot, w.fence, w.rally), indent=4) + "\n"


FORMAT = Format(FileFormat.PLAN, "QGroundControl .plan JSON (and its older .mission JSON)", _read,
                suffixes=(".plan", ".mission"), json=True, told_by='a QGroundControl plan ("fileType": "Plan")',
                sniff=lambda c: is_plan(c.json()), mission=True, write=_write, writes=(".plan",),
                title="a QGroundControl plan", keeps_fence=True)
