"""QGC WPL 110: the tab-separated text mission of Mission Planner, QGroundControl and MAVProxy.

A header line ``QGC WPL 110``, then one row per item: index, current, frame,
command, param1..4, lat (param5), lon (param6), alt (param7), autocontinue.
By the convention of all three, row 0 is home when it is a NAV_WAYPOINT (the
autopilot overwrites it: ArduPilot keeps seq 0 for home).

Real files are not all clean (``../shared/fixtures/real-world/PROVENANCE.md``):
this reader takes comment and blank lines anywhere, CRLF, fields padded with
spaces or separated by spaces, and no final newline; it refuses, with the
line, a file without its header, rows out of order, unknown commands or
frames, and positions that are no place on Earth.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.names import command_name
from executive.mission.fence import FENCE_HOME_CIRCLE, FenceShape
from executive.mission.files.document import (
    FENCE_COMMANDS,
    RALLY_COMMANDS,
    FileFormat,
    MissionDocument,
    SourceItem,
)
from executive.mission.files.format import Content, Format
from executive.mission.types import check_coordinate
from executive.schema.yaml_source import Problems, SchemaError

HEADER = re.compile(r"^QGC\s+WPL\s+(\d+)\s*$")
ROW_FIELDS = "index, current, frame, command, param1..4, lat, lon, alt, autocontinue"


def is_wpl(text: str) -> bool:
    line = _first_line(text)
    return line is not None and line.startswith("QGC WPL")


def _first_line(text: str) -> str | None:
    for line in text.splitlines():
        stripped = line.strip()
        if stripped and not stripped.startswith("#"):
            return stripped
    return None


def looks_like_headerless_rows(text: str) -> bool:
    """Rows of 12 numbers with no header: a WPL file that lost its first line."""
    line = _first_line(text)
    if line is None:
        return False
    fields = line.split()
    return len(fields) in (11, 12) and all(is_number(f) for f in fields)


def is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read(path: Path, text: str) -> MissionDocument:
    errors: list[SchemaError] = []
    rows: list[tuple[int, list[str]]] = []
    header_seen = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if not header_seen:
            m = HEADER.match(line)
            if m is None:
                raise SchemaError(f"{path}:{number}", f"no 'QGC WPL 110' header: the first line is {line[:60]!r}; "
                                                      f"a QGC WPL file starts with the line QGC WPL 110")
            if m.group(1) != "110":
                raise SchemaError(f"{path}:{number}", f"QGC WPL version {m.group(1)} is not supported; "
                                                      f"expected QGC WPL 110")
            header_seen = True
            continue
        rows.append((number, line.split()))
    if not header_seen:
        raise SchemaError(f"{path}:1", "empty: expected a 'QGC WPL 110' header and rows")
    items: list[SourceItem] = []
    for expected, (number, fields) in enumerate(rows):
        try:
            items.append(_row(path, number, fields, expected))
        except SchemaError as exc:
            errors.append(exc)
    if errors:
        raise Problems(errors)
    home = None
    if items and items[0].command == mavlink.MAV_CMD_NAV_WAYPOINT:
        home, items = items[0], items[1:]
    return _document(path, home, items)


def _row(path: Path, number: int, fields: list[str], expected: int) -> SourceItem:
    where = f"{path}:{number}"
    if len(fields) != 12:
        raise SchemaError(where, f"{len(fields)} fields; a QGC WPL 110 row has 12 ({ROW_FIELDS})")
    try:
        index, _current, frame, command = (int(f) for f in fields[:4])
        autocontinue = int(fields[11])
    except ValueError:
        raise SchemaError(where, f"index, current, frame, command and autocontinue must be whole numbers: "
                                 f"{' '.join(fields[:4])} … {fields[11]}") from None
    try:
        params = tuple(float(f) for f in fields[4:11])
    except ValueError:
        raise SchemaError(where, f"param1..7 must be numbers: {' '.join(fields[4:11])}") from None
    if index != expected:
        raise SchemaError(where, f"row index {index}, expected {expected}: rows are numbered 0, 1, 2, … in order")
    if command not in mavlink.enums["MAV_CMD"] and command not in FENCE_COMMANDS:
        raise SchemaError(where, f"command {command} is not a MAV_CMD of MAVLink (common and ardupilotmega)")
    if frame not in mavlink.enums["MAV_FRAME"]:
        raise SchemaError(where, f"frame {frame} is not a MAV_FRAME")
    if autocontinue not in (0, 1):
        raise SchemaError(where, f"autocontinue {autocontinue} must be 0 or 1")
    item = SourceItem(command, frame, params, autocontinue, where)  # type: ignore[arg-type]
    check_item(item)
    return item


def check_item(item: SourceItem) -> None:
    """A located item's position must be a place on Earth (0/0 means "here") with a finite altitude."""
    if item.located or item.command in FENCE_COMMANDS or item.command in RALLY_COMMANDS:
        problem = check_coordinate(item.lat, item.lon)
        if problem is None and not math.isfinite(item.alt):
            problem = f"altitude {item.alt} is not a finite number"
        if problem:
            raise SchemaError(item.where, f"{command_name(item.command)}: {problem}")


def _document(path: Path, home: SourceItem | None, items: list[SourceItem]) -> MissionDocument:
    """Fence vertices and rally points stored as rows are a fence and rally points, not mission items."""
    mission, fence_rows, rally, notes = [], [], [], []
    for item in items:
        if item.command in FENCE_COMMANDS:
            fence_rows.append(item)
        elif item.command in RALLY_COMMANDS:
            rally.append(item)
        else:
            mission.append(item)
    fence, fence_notes = fence_from_rows(fence_rows)
    notes += fence_notes
    return MissionDocument(path, FileFormat.WPL, (), tuple(mission), home, tuple(fence), tuple(rally), tuple(notes))


def fence_from_rows(rows: list[SourceItem]) -> tuple[list[FenceShape], list[str]]:
    """Polygons from runs of vertex rows (param1: the vertex count), circles from circle rows."""
    shapes: list[FenceShape] = []
    notes: list[str] = []
    i = 0
    while i < len(rows):
        row = rows[i]
        if row.command in (mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION):
            shapes.append(FenceShape(row.command == mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                     center=(row.lat, row.lon), radius_m=row.params[0], where=row.where))
            i += 1
            continue
        if row.command == FENCE_HOME_CIRCLE:
            shapes.append(FenceShape(True, radius_m=row.params[0], where=row.where, around_home=True))
            i += 1
            continue
        if row.command == mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT:
            notes.append(f"{row.where}: fence return point not kept")
            i += 1
            continue
        run = [row]
        while (i + len(run) < len(rows) and rows[i + len(run)].command == row.command
               and len(run) < max(int(row.params[0]), 1)):
            run.append(rows[i + len(run)])
        if len(run) != int(row.params[0]):
            notes.append(f"{row.where}: fence polygon declares {int(row.params[0])} vertices (param1) "
                         f"but has {len(run)}")
        shapes.append(FenceShape(row.command == mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                 tuple((r.lat, r.lon) for r in run), where=row.where))
        i += len(run)
    return shapes, notes


def write(items: list[SourceItem], home: SourceItem | None) -> str:
    """QGC WPL 110 text: row 0 is ``home`` (a NAV_WAYPOINT at 0/0 when not known), as every reader expects."""
    rows = [home or SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL, (0.0,) * 7)]
    rows += items
    lines = ["QGC WPL 110"]
    for seq, it in enumerate(rows):
        lines.append("\t".join([str(seq), str(int(seq == 0)), str(it.frame), str(it.command),
                                *(_number(v, 8) for v in it.params[:6]), _number(it.params[6], 6),
                                str(it.autocontinue)]))
    return "\n".join(lines) + "\n"


def _number(v: float, places: int) -> str:
    """Fixed places as Mission Planner writes them, unless that would change the value."""
    if math.isnan(v):
        return "nan"
    text = f"{v:.{places}f}"
    return text if float(text) == v else repr(v)


def refusal(content: Content) -> SchemaError | None:
    """Text of this family bt-exec does not read: WPL rows without their header, MAVProxy's fence or rally
    points (lat lon pairs without a header)."""
    text, path = content.text or "", content.path
    if looks_like_headerless_rows(text):
        line = 1 + next(i for i, row in enumerate(text.splitlines())
                        if row.strip() and not row.strip().startswith("#"))
        return SchemaError(f"{path}:{line}", "rows of 12 numbers but no 'QGC WPL 110' header line; "
                                             "a QGC WPL file starts with the line QGC WPL 110")
    fields = (_first_line(text) or "").replace(",", " ").split()
    if len(fields) == 2 and all(is_number(f) for f in fields):
        return SchemaError(f"{path}:1", "lat/lon pairs without a header: a MAVProxy fence or rally file, "
                                        "not a mission or PoI file (for PoIs as CSV, add the header line lat,lon)")
    return None


def _read(content: Content) -> MissionDocument:
    assert content.text is not None
    return read(content.path, content.text)


FORMAT = Format(FileFormat.WPL, "QGC WPL 110 text (.waypoints, .txt) from Mission Planner, QGroundControl or MAVProxy",
                _read, suffixes=(".waypoints", ".txt"), sniff=lambda c: c.text is not None and is_wpl(c.text),
                refuse=refusal, mission=True, write=lambda w: write(list(w.items), w.home),
                writes=(".waypoints", ".txt"), title="a QGC WPL")
