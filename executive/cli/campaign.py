"""bt-exec campaign MISSION.yaml: fly the mission many times on the simulator against random faults, check every
flight against the rules, and report (executive.campaign)."""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

from executive.cli.campaign_setup import engine_or_said, flown_on, settled, to_fly
from executive.cli.inputs import report_problems
from executive.cli.options import verbosity
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_ABORTED, EXIT_BAD_INPUT, EXIT_COMPLETED

NAME = "campaign"


def _count(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value}: expected a whole number of 1 or more")
    return value


def _numbers(text: str) -> tuple[int, ...]:
    try:
        return tuple(_count(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected flight numbers of 1 or more, N[,N...]") from None


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="fly a mission many times on the simulator against random faults, each flight checked against "
                   "the rules, and report", allow_abbrev=False)
    p.add_argument("mission", help="mission YAML file, or a fleet file (its vehicles: key): then each flight is a "
                                   "fleet mission of a random world")
    p.add_argument("--flights", type=_count, default=100, help="how many flights (of a fleet file: fleet "
                                                                "missions) [%(default)s]")
    p.add_argument("--seed", type=int, default=1, help="the campaign's seed: flight N of a seed is always the same "
                                                       "flight [%(default)s]")
    p.add_argument("--faults", default="all", metavar="SPEC",
                   help="all | none | CLASS[=RATE],...: the fault classes and the chance a flight has each "
                        "(battery, gps, outage, loss, garbage, pilot, push, failsafe, refusal, odd_ack, nack, "
                        "dup; a fleet file's also dropout, two_dropouts, coordinator_restart, push_towards) "
                        "[%(default)s]")
    p.add_argument("--world", choices=("random", "mission"), default="random",
                   help="random: each flight its own home and PoIs; mission: the mission's own [%(default)s]")
    p.add_argument("--autopilot", choices=("ardupilot", "px4", "ardupilot-sitl"), default="ardupilot",
                   help="what the flights fly against: the simulator's ArduCopter or PX4 personality (the stepped "
                        "clock), or a real ArduCopter, one SITL per flight (the machine's clock, --sitl-speedup; "
                        "the faults it can take: battery, gps, outage, loss, garbage, pilot, failsafe) "
                        "[%(default)s]")
    p.add_argument("--sitl", metavar="DIR", help="with --autopilot ardupilot-sitl: the folder of arducopter and "
                                                 "copter.parm [$BTEXEC_SITL, else ../shared/ardupilot-sitl]")
    p.add_argument("--sitl-speedup", type=_count, default=10, metavar="N",
                   help="with --autopilot ardupilot-sitl: SITL's --speedup [%(default)s]")
    p.add_argument("--only", type=_numbers, metavar="N[,N...]",
                   help="fly only these flights of the campaign (each the same flight as in the whole campaign)")
    p.add_argument("-o", "--output", metavar="DIR", default="campaign",
                   help="the campaign's folder: a flight per folder, then campaign.json and campaign.html; a "
                        "campaign stopped there resumes where it stopped [%(default)s]")
    p.add_argument("--workers", type=_count, default=os.cpu_count() or 1,
                   help="local worker processes [the machine's CPUs]")
    p.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                   help="run the flights on Ray (the campaign extra): on this machine, or the cluster at ADDRESS "
                        "(ray start --head on one machine, ray start --address HEAD:6379 on the others)")
    p.add_argument("--json", action="store_true", help="print the campaign's report as one JSON object")
    p.add_argument("--fleet-target", choices=("stepped", "process", "sitl"),
                   help="a fleet file's missions: all on one stepped clock in one process, bt-exec fleet --sim "
                        "as processes on the machine's clock, or one SITL per vehicle (sitl: what --autopilot "
                        "ardupilot-sitl picks, every vehicle an ArduCopter) [stepped where installed, else process]")
    p.add_argument("--vehicles", type=int, metavar="N",
                   help="a fleet file's missions: N vehicles each (2 to 8) [each mission draws 2 to 8]")
    p.add_argument("--reallocation-limit", type=float, default=5.0, metavar="S",
                   help="a fleet file's missions: a drop-out's PoIs re-planned within this, on the coordinator's "
                        "clock [%(default)s]")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.fleet.file import is_fleet_file
    if is_fleet_file(args.mission):
        from executive.cli.fleet_campaign import run as run_fleet
        return run_fleet(args)
    from executive.campaign.flight import CampaignMission, finished
    from executive.campaign.schedule import MissionLimits, draw, parse_rates
    try:
        rates = parse_rates(args.faults)
    except ValueError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        mission = CampaignMission.read(Path(args.mission))  # the whole mission validates before any flight
    except Problems as exc:
        return report_problems(exc)
    random_world = args.world == "random" and mission.random_world
    folder = Path(args.output)
    about = {"mission": str(mission.path), "seed": args.seed, "faults": args.faults,
             "world": "random" if random_world else "mission", "autopilot": args.autopilot}
    personality = "px4" if args.autopilot == "px4" else "ardupilot"  # the simulator's, without a target
    target = None
    if args.autopilot == "ardupilot-sitl":
        from executive.campaign.sitl_target import SitlTarget
        from executive.sitl.arducopter import missing, sitl_folder
        problem = missing(sitl_folder(args.sitl))
        if problem:
            print(f"bt-exec: --autopilot ardupilot-sitl: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
        settings = ["--seed", str(args.seed), "--faults", args.faults, "--world", args.world, "--autopilot",
                    args.autopilot, "--sitl-speedup", str(args.sitl_speedup)]
        if args.sitl:
            settings += ["--sitl", str(Path(args.sitl).resolve())]
        target = SitlTarget(str(sitl_folder(args.sitl).resolve()), float(args.sitl_speedup),
                            (str(mission.path), *settings))
        about["sitl_speedup"] = args.sitl_speedup
    if not settled(folder, about):
        return EXIT_BAD_INPUT
    limits = MissionLimits.of({**mission.parameters, **(target.parameters if target is not None else {})})
    numbers = args.only or range(1, args.flights + 1)
    specs = [draw(args.seed, n, rates, limits, random_world, args.autopilot) for n in numbers]
    folders = [folder / "flights" / f"{s.number:06d}" for s in specs]
    records, todo = to_fly(specs, folders, finished, "flight", "flights", folder)
    engine = engine_or_said(args)
    if engine is None:
        return EXIT_BAD_INPUT
    started, cpu = time.monotonic(), time.process_time()
    progress = _Progress(len(specs), len(records))
    runs = engine.run(mission, [s for s, _ in todo], [w for _, w in todo], personality, target)
    if not flown_on(engine, runs, records, progress.flown, "flights", len(specs), folder):
        return EXIT_ABORTED
    wall = time.monotonic() - started
    from executive.campaign.report import summarise, write
    about.update(engine=engine.name, workers=engine.workers, wall_s=round(wall, 1), flown_now=len(todo),
                 flights_per_min=round(60 * len(todo) / wall, 1) if todo and wall > 0 else None,
                 driver_cpu_s=round(time.process_time() - cpu, 2))
    report = summarise(records, about)
    data, page = write(folder, report)
    progress.close()
    if args.json:
        print(json.dumps(report))
        return EXIT_ABORTED if report["violations"] else EXIT_COMPLETED
    outcomes = ", ".join(f"{k} {v}" for k, v in sorted(report["by_outcome"].items()))
    print(f"{len(records)} flights ({outcomes}); {report['flights_with_violations']} with a violation; "
          f"{wall:.1f} s for {len(todo)} flown now on {engine.name}; {data}, {page}")
    for v in report["violations"][:10]:
        print(f"  flight {v['flight']} (seed {v['seed']}): {v['rule']}: {v['detail']}\n    {v['command']}")
    return EXIT_ABORTED if report["violations"] else EXIT_COMPLETED


class _Progress:
    """A line on stderr that says how far the campaign is (rewritten in place on a terminal)."""

    def __init__(self, total: int, done: int) -> None:
        self.total, self.done, self.bad = total, done, 0
        self.tty = sys.stderr.isatty()
        self._said = -1

    def flown(self, record: dict[str, Any]) -> None:
        self.done += 1
        self.bad += bool(record["violations"])
        line = f"flights {self.done}/{self.total}, {self.bad} with a violation"
        if self.tty:
            print(f"\r{line}", end="", file=sys.stderr, flush=True)
        elif self.done * 10 // self.total != self._said:
            self._said = self.done * 10 // self.total
            print(line, file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.tty:
            print(file=sys.stderr)
