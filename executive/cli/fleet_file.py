"""`check`, `plan` and `render` of a fleet file (told by its `vehicles:` key): the file checked whole, the work
allocated over the vehicles from their homes, each vehicle's share planned as its own mission plans it."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from executive.cli.inputs import leaves, report_problems
from executive.schema.counts import counted
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED


def _planned(path: str, args: argparse.Namespace) -> tuple[Any, int]:
    """(the fleet's plan, 0), or (None, exit code) with the problems printed."""
    from executive.fleet.file import load_fleet
    from executive.fleet.planning import plan_fleet
    try:
        fleet = load_fleet(path, leaves())
    except Problems as exc:
        return None, report_problems(exc)
    home = None
    if getattr(args, "home", None):
        from executive.cli.flight import parse_home
        try:
            (lat, lon), alt = parse_home(args.home)
        except ValueError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return None, EXIT_BAD_INPUT
        home = (lat, lon, alt)
    try:
        plan = plan_fleet(fleet, home)
    except ImportError as exc:
        if getattr(args, "command", None) == "check":  # the file is good; its allocation is not planned
            print(f"{path}: ok (fleet of {counted(len(fleet.vehicles), 'vehicle')}); note: its work is not "
                  f"allocated: {exc}")
            return None, EXIT_COMPLETED
        print(f"{path}: {exc}", file=sys.stderr)
        return None, EXIT_BAD_INPUT
    except (ValueError, Problems) as exc:
        print(f"{path}: {exc}", file=sys.stderr)
        return None, EXIT_BAD_INPUT
    refused = plan.uncovered + vehicle_problems(plan, getattr(args, "autopilot", None))
    for why in refused:
        print(f"{path}: {why}", file=sys.stderr)
    return plan, EXIT_BAD_INPUT if refused else EXIT_COMPLETED


def check(path: str, args: argparse.Namespace) -> int:
    plan, code = _planned(path, args)
    if plan is None or code:
        return code
    a = plan.allocation
    print(f"{path}: ok (fleet of {counted(len(plan.fleet.vehicles), 'vehicle')}, {counted(len(plan.pois), 'PoI')})")
    print(f"{path}: note: planned makespan about {a.makespan_s / 60:.1f} min"
          + (f", against {a.single_vehicle_s / 60:.1f} min for {plan.fleet.vehicles[0].name} alone"
             if a.single_vehicle_s else ""))
    for note in plan.notes:
        print(f"{path}: note: {note}")
    return EXIT_COMPLETED


def plan(args: argparse.Namespace) -> int:
    if args.output or args.survey:
        option = "-o" if args.output else "--survey"
        print(f"bt-exec: {option} is for a mission; {args.mission} is a fleet file (each vehicle's mission: "
              f"bt-exec fleet)", file=sys.stderr)
        return EXIT_BAD_INPUT
    planned, code = _planned(args.mission, args)
    if planned is None:
        return code
    summary = planned.summary()
    if args.json:
        print(json.dumps(summary))
        return code
    a = planned.allocation
    print(f"{args.mission}: {planned.fleet.name}: {counted(len(planned.pois), 'PoI')} over "
          f"{counted(len(planned.fleet.vehicles), 'vehicle')}, objective {a.objective} "
          f"(solved in {a.solve_s:.1f} s)")
    for vehicle in summary["vehicles"]:
        home = vehicle["home"]
        order = " ".join(str(n) for n in vehicle["pois"]) or "none"
        print(f"  {vehicle['name']}: from {home[0]:.7f}, {home[1]:.7f} at {vehicle['altitude_m']:g} m: "
              f"{counted(len(vehicle['pois']), 'PoI')}, {vehicle['length_m']:.0f} m, about "
              f"{vehicle['estimate_s'] / 60:.1f} min and {vehicle['battery_needed_pct']:.0f} % of the pack; "
              f"PoIs {order}")
    line = f"makespan: about {a.makespan_s / 60:.1f} min"
    if a.single_vehicle_s:
        line += (f", against {a.single_vehicle_s / 60:.1f} min for {planned.fleet.vehicles[0].name} alone "
                 f"({a.single_vehicle_s / max(a.makespan_s, 1e-9):.1f}x)")
    print(line)
    for note in planned.notes:
        print(f"note: {note}")
    return code


def render(args: argparse.Namespace) -> int:
    """One diagram per vehicle: OUT-<vehicle>.svg, its tree with its own parameters filled in."""
    from executive.fleet.file import load_fleet
    from executive.review.render import RenderError, diagram
    from executive.tree.loader.build import resolved
    registry = leaves()
    try:
        fleet = load_fleet(args.file, registry)
    except Problems as exc:
        return report_problems(exc)
    out = Path(args.output)
    for vehicle in fleet.vehicles:
        assert vehicle.mission is not None
        target = out.with_name(f"{out.stem}-{vehicle.name}{out.suffix}")
        tree = vehicle.mission.tree
        root = resolved(tree, vehicle.parameters, registry)
        title = f"{fleet.name}: {vehicle.name} ({fleet.path.name})"
        try:
            fmt = diagram(root, registry, title, str(tree.path), None).write(target)
        except RenderError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(f"{target}: {fmt} of {vehicle.name} in {args.file}")
    return EXIT_COMPLETED


def vehicle_problems(plan: Any, autopilot: Any = None) -> list[str]:
    """Each vehicle's share written as its own mission file and loaded, then planned from its home with the
    flight's checks (its distance limit, its pack): what would refuse it, "vehicle: why"."""
    import tempfile

    import yaml

    from executive.autopilots.identity import Autopilot
    from executive.cli.flight import full_pack_note, mission_flight
    from executive.flight.mission_file import load_mission
    problems = []
    registry = leaves()
    with tempfile.TemporaryDirectory(prefix="bt-exec-fleet-") as tmp:
        for vehicle in plan.fleet.vehicles:
            if not plan.shares[vehicle.name]:
                continue
            path = Path(tmp) / f"{vehicle.name}.yaml"
            path.write_text(yaml.safe_dump(plan.document(vehicle), sort_keys=False))
            try:
                mission = load_mission(path, registry)
            except Problems as exc:
                problems += [f"{vehicle.name} ({vehicle.where}): {e.message}" for e in exc.errors]
                continue
            start = plan.homes[vehicle.name][:2]
            flavour = Autopilot(autopilot) if autopilot else vehicle.autopilot.to_build_for()
            try:
                flight = mission_flight(mission, flavour, start, start)
            except ValueError as exc:
                problems.append(f"{vehicle.name} ({vehicle.where}): {exc}")
                continue
            short = full_pack_note(mission, flight, start)
            if short:
                problems.append(f"{vehicle.name} ({vehicle.where}): {short}")
    return problems
