"""bt-exec campaign FLEET.yaml: fly many random fleet missions (a fleet file is told by its ``vehicles:`` key),
check each against the fleet's rules, and report (executive.campaign.fleet_campaign)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from executive.cli.inputs import report_problems
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED

# What a fleet campaign does not take of the flight campaign's options.
FLIGHT_ONLY = {"world": "random", "autopilot": "ardupilot", "sitl": None, "sitl_speedup": 10}


def run(args: argparse.Namespace) -> int:
    from executive.campaign.fleet_campaign import FleetCampaign, default_target, draw_spec, finished, fly_mission
    from executive.campaign.fleet_world import NAMES, BaseFleet, parse_fleet_rates
    sitl = getattr(args, "autopilot", None) == "ardupilot-sitl"  # every vehicle on an ArduCopter SITL of its own
    given = [k for k, default in FLIGHT_ONLY.items() if getattr(args, k, default) != default
             and not (sitl and k in ("autopilot", "sitl"))]
    if given:
        names = ", ".join("--" + k.replace("_", "-") for k in given)
        print(f"bt-exec: {args.mission} is a fleet file: {names} are a flight campaign's; each fleet mission "
              f"draws its own world and its vehicles' personalities", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        rates, fleet_rates = parse_fleet_rates(args.faults)
    except ValueError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        base = BaseFleet.read(Path(args.mission))  # the whole fleet file validates before any mission
    except Problems as exc:
        return report_problems(exc)
    target = args.fleet_target or ("sitl" if sitl else default_target())
    if sitl or target == "sitl":
        if sitl and target != "sitl":
            print(f"bt-exec: --autopilot ardupilot-sitl flies on SITL: not --fleet-target {target}", file=sys.stderr)
            return EXIT_BAD_INPUT
        import os

        from executive.sitl.arducopter import SITL_ENV, missing, sitl_folder
        problem = missing(sitl_folder(args.sitl))
        if problem:
            print(f"bt-exec: --autopilot ardupilot-sitl: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if args.sitl:  # the missions' workers (spawned, or Ray's on this machine) find it there
            os.environ[SITL_ENV] = str(Path(args.sitl).resolve())
    if args.vehicles is not None and not 2 <= args.vehicles <= len(NAMES):
        print(f"bt-exec: --vehicles {args.vehicles}: expected 2 to {len(NAMES)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    campaign = FleetCampaign(base, args.seed, args.faults, target, reallocation_limit_s=args.reallocation_limit,
                             vehicles=args.vehicles, rates=tuple(sorted(rates.items())),
                             fleet_rates=tuple(sorted(fleet_rates.items())))
    folder = Path(args.output)
    about = {"fleet": str(base.path), "seed": args.seed, "faults": args.faults, "target": target,
             "reallocation_limit_s": args.reallocation_limit, "vehicles": args.vehicles}
    from executive.cli.campaign_setup import engine_or_said, flown_on, settled, to_fly
    if not settled(folder, about):
        return EXIT_BAD_INPUT
    numbers = args.only or range(1, args.flights + 1)
    try:
        specs = [draw_spec(campaign, n) for n in numbers]
    except ValueError as exc:  # no place for the homes the fence allows
        print(f"bt-exec: {args.mission}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    folders = [folder / "missions" / f"{s.number:06d}" for s in specs]
    records, todo = to_fly(specs, folders, finished, "mission", "missions", folder)
    engine = engine_or_said(args)
    if engine is None:
        return EXIT_BAD_INPUT
    started, cpu = time.monotonic(), time.process_time()
    def said(record: dict[str, Any]) -> None:
        print(f"missions {len(records)}/{len(specs)}, mission {record['mission']['number']}: "
              f"{len(record['violations'])} violations", file=sys.stderr, flush=True)

    runs = engine.run(campaign, [s for s, _ in todo], [w for _, w in todo], function=fly_mission)
    if not flown_on(engine, runs, records, said, "missions", len(specs), folder):
        return EXIT_ABORTED
    wall = time.monotonic() - started
    from executive.campaign.fleet_report import html_page, summarise
    about.update(engine=engine.name, workers=engine.workers, wall_s=round(wall, 1), flown_now=len(todo),
                 missions_per_min=round(60 * len(todo) / wall, 1) if todo and wall > 0 else None,
                 driver_cpu_s=round(time.process_time() - cpu, 2))
    report = summarise(records, about)
    data, page = folder / "campaign.json", folder / "campaign.html"
    data.write_text(json.dumps(report, indent=1) + "\n")
    page.write_text(html_page(report))
    if args.json:
        print(json.dumps(report))
    else:
        outcomes = ", ".join(f"{k} {v}" for k, v in sorted(report["by_outcome"].items()))
        print(f"{len(records)} fleet missions ({outcomes}); {report['missions_with_violations']} with a "
              f"violation; {wall:.1f} s for {len(todo)} flown now on {engine.name} ({target} target); "
              f"{data}, {page}")
        for v in report["violations"][:10]:
            who = f" {v['vehicle']}" if v.get("vehicle") else ""
            when = "" if v.get("t") is None else f" at t={v['t']} s"
            print(f"  mission {v['mission']}{who}{when}: {v['rule']}: {v['detail']}\n    {v['command']}")
    return EXIT_ABORTED if report["violations"] else EXIT_COMPLETED
