"""bt-exec plan: the exact items a mission would upload, each with its role, without connecting."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.autopilots.identity import Autopilot
from executive.autopilots.registry import autopilot_names
from executive.cli.flight import full_pack_note, mission_flight, parse_home
from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    verbosity,
)
from executive.cli.paths import unwritable
from executive.cli.show import item_line
from executive.flight.mission_file import load_mission
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED

NAME = "plan"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="the exact items a mission would upload, without connecting", allow_abbrev=False)
    p.add_argument("mission", help="mission YAML file, a fleet file (its vehicles' routes), or a bare area (KML/KMZ "
                                   "or GeoJSON Polygon): its survey grid")
    p.add_argument("--home", metavar="LAT,LON[,ALT]",
                    help="the take-off point (default: the PoI file's home, else its first PoI); "
                         "write --home=-30.07,-51.11 for a negative latitude")
    p.add_argument("--autopilot", choices=autopilot_names(),
                    help="build for this autopilot (default: the mission's, else ardupilot)")
    p.add_argument("-o", "--output", metavar="FILE.waypoints|FILE.plan|FILE.kml",
                    help="write the items for Mission Planner or QGroundControl, or the route, PoIs, fence and "
                         "rally points as KML for Google Earth")
    p.add_argument("--survey", action="append", metavar="KEY=VALUE",
                    help="for a bare area: a survey key (altitude_m, spacing_m, angle_deg, ...) for the preview")
    p.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    verbosity(p)
    return p


def write_rows(output: str, rows: list[tuple[int, str, Any]], start: tuple[float, float],
               home_alt: float, autopilot: Any, shapes: Any, rally: Any) -> str | None:
    """The plan's items written to ``output`` by its suffix; why not, or None."""
    from executive.mission.files import SourceItem, write_mission_file
    home = SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL,
                      (0.0, 0.0, 0.0, 0.0, start[0], start[1], home_alt))
    body = [item for seq, role, item in rows if role != "home"]
    roles = [role for seq, role, _ in rows if role != "home"]
    try:
        write_mission_file(output, body, home, autopilot, shapes, rally, roles=roles)
    except (ValueError, OSError) as exc:
        return str(exc)
    return None


def run(args: argparse.Namespace) -> int:
    from executive.cli.area import is_area_file
    from executive.mission.files import SourceItem, item_json
    problem = args.output and unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if is_area_file(Path(args.mission)):
        return plan_area(args, Path(args.mission))
    from executive.fleet.file import is_fleet_file
    if is_fleet_file(args.mission):
        from executive.cli.fleet_file import plan as plan_fleet
        return plan_fleet(args)
    if args.survey:
        print(f"bt-exec: --survey is for a bare area; {args.mission} is a mission: its survey keys say it",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        mission = load_mission(args.mission, leaves())
    except Problems as exc:
        return report_problems(exc)
    assert mission.document is not None
    autopilot = Autopilot(args.autopilot) if args.autopilot else mission.autopilot.to_build_for()
    notes = list(mission.notes)
    home_alt = 0.0
    if args.home:
        try:
            start, home_alt = parse_home(args.home)
        except ValueError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    elif mission.document.home_position is not None:
        start = mission.document.home_position
        home_alt = mission.document.home.alt if mission.document.home else 0.0
    elif mission.document.pois:
        first = mission.document.pois[0]
        start = (first.lat, first.lon)
        notes.append(f"no home in {mission.document.path or 'the mission'}: planned from PoI 1 as the take-off "
                     f"point (give --home LAT,LON to plan from the real one)")
    else:
        print(f"bt-exec: {mission.path}: no home and no PoIs to plan from; give --home LAT,LON", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        flight = mission_flight(mission, autopilot, start, start)
    except ValueError as exc:
        print(f"{mission.path}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    rows = flight.item_rows()
    short = full_pack_note(mission, flight, start)
    if short:
        notes.append(short)
    from executive.autopilots.capacity import capacity_note
    too_many = capacity_note(len(rows) + (0 if rows and rows[0][1] == "home" else 1), autopilot)
    if too_many:
        notes.append(too_many)
    if args.output:
        problem = write_rows(args.output, rows, start, home_alt, autopilot, mission.geofence.shapes,
                             tuple(SourceItem.from_mission_item(it) for it in mission.geofence.rally_items()))
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    out = {"mission": str(mission.path), "autopilot": autopilot, "take_off": list(start),
           "items": [dict(item_json(item), seq=seq, role=role) for seq, role, item in rows],
           "route": flight.route.summary() if flight.route else None, "notes": notes, "file": args.output,
           "fence": [dict(item_json(item), seq=seq, role=role) for seq, role, item in fence_rows(mission)[0]],
           "rally": [dict(item_json(item), seq=seq, role=role) for seq, role, item in fence_rows(mission)[1]]}
    if args.json:
        print(json.dumps(out))
        return EXIT_COMPLETED
    for seq, role, item in rows:
        print(f"{seq:4d}  " + item_line(dict(item_json(item), where=role)))
    if flight.route:
        r = flight.route
        print(f"route: {r.method}, {r.length_m:.0f} m, about {r.flight_time_s / 60:.1f} min and "
              f"{r.battery_needed_pct or 0:.0f} % of the pack; PoI order {' '.join(str(i + 1) for i in r.order)}")
    fence, rally = fence_rows(mission)
    for label, listed in (("fence", fence), ("rally", rally)):
        for seq, role, item in listed:
            print(f"{label} {seq:2d}  " + item_line(dict(item_json(item), where=role)))
    for note in notes:
        print(f"note: {note}")
    if args.output:
        print(f"{len([r for r in rows if r[1] != 'home'])} items and the home row written to {args.output}")
    return EXIT_COMPLETED


def plan_area(args: argparse.Namespace, path: Path) -> int:
    """`bt-exec plan AREA`: the survey grid's items, as a mission over that area would upload them."""
    from executive.cli.area import area_instead, measure, survey_values
    from executive.mission.builder import BuildParameters
    from executive.mission.files import item_json
    from executive.mission.files.document import FileFormat, MissionDocument
    from executive.mission.flight_plan import plan_flight
    from executive.mission.route.estimate import RouteParameters
    from executive.mission.survey import Survey
    from executive.mission.types import PoiUse
    area = area_instead(path)
    assert area is not None
    try:
        values, defaults = survey_values(args.survey or [], area)
        survey = Survey.from_settings(area, values, area.settings.get("camera"))
        pois = survey.pois()
    except ValueError as exc:
        print(f"bt-exec: {path}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    notes = []
    if defaults:
        notes.append(f"a preview with {', '.join(defaults)} (no mission says them): give --survey KEY=VALUE, or "
                     f"write the mission (pois: {{survey: {{area: {{file: {path.name}}}, ...}}}})")
    if args.home:
        try:
            start, _ = parse_home(args.home)
        except ValueError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    else:
        start = (pois[0].lat, pois[0].lon)
        notes.append("planned from the grid's first point as the take-off point (give --home LAT,LON to plan "
                     "from the real one)")
    autopilot = Autopilot(args.autopilot) if args.autopilot else Autopilot.ARDUPILOT
    document = MissionDocument(path, FileFormat.KML, tuple(pois), ordered=True)
    altitude = float(values["altitude_m"])
    try:
        flight = plan_flight(document, PoiUse.POIS, BuildParameters(altitude_m=altitude),
                             RouteParameters(altitude_m=altitude), autopilot, start, start)
    except ValueError as exc:
        print(f"bt-exec: {path}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    rows = flight.item_rows()
    if args.output:
        problem = write_rows(args.output, rows, start, 0.0, autopilot, (), ())
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    described = survey.describe(pois)
    if args.json:
        print(json.dumps({"area": measure(area), "survey": described, "autopilot": autopilot,
                          "take_off": list(start), "file": args.output, "notes": notes,
                          "route": flight.route.summary() if flight.route else None,
                          "items": [dict(item_json(item), seq=seq, role=role) for seq, role, item in rows]}))
        return EXIT_COMPLETED
    shown = measure(area)
    print(f"{path}: area of {len(shown['vertices'])} vertices, {shown['area_m2']:,.0f} m², perimeter "
          f"{shown['perimeter_m']:,.0f} m; {described}")
    for seq, role, item in rows:
        print(f"{seq:4d}  " + item_line(dict(item_json(item), where=role)))
    if flight.route:
        r = flight.route
        print(f"route: {r.length_m:.0f} m, about {r.flight_time_s / 60:.1f} min and {r.battery_needed_pct or 0:.0f} "
              f"% of the pack")
    for note in notes:
        print(f"note: {note}")
    if args.output:
        print(f"{len([r for r in rows if r[1] != 'home'])} items and the home row written to {args.output}")
    return EXIT_COMPLETED


def fence_rows(mission: Any) -> tuple[list[tuple[int, str, Any]], list[tuple[int, str, Any]]]:
    """(seq, role, SourceItem) of the fence and rally lists as UploadFence sends them (mission_type FENCE, RALLY)."""
    from executive.mission.files import SourceItem
    fence: list[tuple[int, str, Any]] = []
    for shape in mission.geofence.shapes:
        role = shape.label + (f": {shape.where}" if shape.where else "")
        fence += [(len(fence), role, SourceItem.from_mission_item(it)) for it in shape.mission_items()]
    rally = [(n, f"rally point {n + 1}" + (f": {p.where}" if p.where else ""), SourceItem.from_mission_item(
        p.mission_item())) for n, p in enumerate(mission.geofence.rally)]
    return fence, rally
