"""bt-exec check: validate mission and tree files without connecting."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from executive.autopilots.registry import autopilot_names
from executive.cli.flight import build_params, full_pack_note, mission_flight, parse_home
from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    verbosity,
)
from executive.flight.mission_file import Mission, load_any
from executive.schema.counts import counted
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT

NAME = "check"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(NAME, help="validate mission or tree files", allow_abbrev=False)
    p.add_argument("files", nargs="+", metavar="FILE.yaml")
    p.add_argument("--home", metavar="LAT,LON[,ALT]",
                   help="also plan each mission from this home and run the flight's distance and battery checks "
                        "(a full pack), as bt-exec plan does; write --home=-30.07,-51.11 for a negative latitude")
    p.add_argument("--autopilot", choices=autopilot_names(),
                   help="with --home: build for this autopilot (default: the mission's, else ardupilot)")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    code = 0
    try:
        registry = leaves()
    except Problems as exc:
        return report_problems(exc)
    home = None
    if args.home:
        try:
            home, _ = parse_home(args.home)
        except ValueError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    for path in args.files:
        if Path(path).suffix.lower() not in (".yaml", ".yml") and _is_poi_file(path):
            print(f"{path}: a PoI or mission file, not a mission or tree YAML: `bt-exec show {path}` reads and "
                  f"checks it; a mission flies it with pois: {{file: {Path(path).name}}}", file=sys.stderr)
            code = EXIT_BAD_INPUT
            continue
        try:
            loaded = load_any(path, registry)
        except Problems as exc:
            if _is_fleet_file(path):  # no mission (it has vehicles:): the fleet's code loads only for a fleet file
                from executive.cli.fleet_file import check as check_fleet
                code = check_fleet(path, args) or code
                continue
            report_problems(exc)
            code = EXIT_BAD_INPUT
            continue
        kind = "mission" if isinstance(loaded, Mission) else "tree"
        planned: list[str] = []
        if isinstance(loaded, Mission) and home is not None:
            problem, planned = _from_home(loaded, home, args.autopilot)
            if problem:
                print(f"{path}: {problem}", file=sys.stderr)
                code = EXIT_BAD_INPUT
                continue
        print(f"{path}: ok ({kind})")
        for note in planned:
            print(f"{path}: note: {note}")
        if isinstance(loaded, Mission):
            for note in loaded.notes:
                print(f"note: {note}")
            for note in autopilot_notes(loaded):
                print(f"{path}: note: {note}")
            fence_line = fence_description(loaded)
            if fence_line:
                print(f"{path}: {fence_line}")
    return code


def fence_description(mission: Mission) -> str | None:
    """One line: the fence and rally points the autopilot will be given, and what bt-exec may do to it."""
    fence = mission.geofence
    if not fence.defined and not fence.rally:
        return None
    parts = [s.label for s in fence.shapes]
    if fence.max_distance_m:
        parts.append(f"{fence.max_distance_m:g} m around home")
    if fence.max_altitude_m:
        parts.append(f"ceiling {fence.max_altitude_m:g} m")
    return (f"fence: {', '.join(parts) or 'none'}; {len(fence.rally)} rally points; action {fence.action}; "
            f"autopilot_fence {mission.autopilot_fence}")


def _from_home(mission: Mission, home: tuple[float, float], autopilot: str | None) -> tuple[str | None, list[str]]:
    """(why a flight from ``home`` is refused, or None; notes): the plan a flight would make, with its checks."""
    from executive.autopilots.capacity import capacity_note
    from executive.autopilots.identity import Autopilot
    flavour = Autopilot(autopilot) if autopilot else mission.autopilot.to_build_for()
    try:
        flight = mission_flight(mission, flavour, home, home)
    except ValueError as exc:
        return f"from home {home[0]:.7f}, {home[1]:.7f}: {exc}", []
    notes = [n for n in (full_pack_note(mission, flight, home),
                         capacity_note(len(flight.plan.items) + (0 if flight.plan.home_slot else 1), flavour)) if n]
    if flight.route is not None:
        r = flight.route
        notes.insert(0, f"from home {home[0]:.7f}, {home[1]:.7f}: {counted(len(flight.pois), 'PoI')}, "
                        f"{r.length_m:.0f} m, "
                        f"about {r.flight_time_s / 60:.1f} min and {r.battery_needed_pct or 0:.0f} % of a full pack")
    return None, notes


def _is_fleet_file(path: str) -> bool:
    from executive.fleet.file import is_fleet_file
    return is_fleet_file(path)


def _is_poi_file(path: str) -> bool:
    from executive.mission.files import SUFFIXES
    return Path(path).suffix.lower() in SUFFIXES


def autopilot_notes(mission: Mission) -> list[str]:
    """What an autopilot will not keep of this mission as written (said at check, again at start)."""
    from executive.mission.builder import autopilot_notes
    params = build_params(mission)
    return autopilot_notes(params, mission.autopilot.to_build_for()) if params else []
