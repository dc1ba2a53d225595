"""bt-exec run MISSION.yaml (and bt-exec MISSION.yaml): fly a mission."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from typing import Any

from executive.api import DEFAULT_BIND
from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    BAUD_PORT,
    connection_url,
    key_of,
    positive_seconds,
    signing_option,
    verbosity,
)
from executive.cli.paths import unwritable
from executive.flight.context import flight_context
from executive.flight.flight import Flight, FlightEnd, FlightError, nothing_left
from executive.flight.mission_file import TICK_HZ_PORT, Mission, load_mission
from executive.flight.options import ApiOptions, FlightOptions
from executive.schema.ports import option
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT

log = logging.getLogger("bt_exec")


NAME = "run"


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(NAME, help="fly a mission", allow_abbrev=False)
    p.add_argument("mission", help="mission YAML file")
    p.add_argument("--connect", type=connection_url, metavar="URL",
                   help="pymavlink connection string (overrides the mission's)")
    p.add_argument("--baud", type=option(BAUD_PORT), help="serial baud rate (overrides the mission's)")
    p.add_argument("--tick-hz", type=option(TICK_HZ_PORT),
                   help="tree ticks per second, 0.1 to 1000 (default: the mission's, or 10)")
    p.add_argument("--log", metavar="FILE.jsonl|DIR/",
                   help="one JSON line per tick that changed something; {time} in the name is the start time, "
                        "a folder gets one file per flight, an existing file is never overwritten")
    p.add_argument("--tlog", metavar="FILE.tlog|DIR/",
                   help="a MAVLink telemetry log of every packet, both directions (QGroundControl, Mission "
                        "Planner, MAVExplorer, mavlogdump.py); named as --log is")
    signing_option(p)
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--watch", action="store_true",
                   help="a live view in the terminal: the tree with statuses and a status line (not when "
                        "stdout is no terminal)")
    p.add_argument("--resume", metavar="LOG.jsonl",
                   help="fly only the PoIs the flight of this --log did not reach (after a battery RTL and a new "
                        "pack); says which it leaves out")
    p.add_argument("--api", metavar="HOST:PORT|unix:PATH", nargs="?", const=DEFAULT_BIND,
                   help=f"serve the onboard API (HTTP + WebSocket, JSON) there while flying (--api alone: "
                        f"{DEFAULT_BIND}, where bt-exec poi|pause|... look by default); port 0: any free one "
                        "(the log says which); beyond loopback it needs --api-token")
    p.add_argument("--api-token", metavar="FILE",
                   help="the onboard API's token (one word of 16+ characters): writes always need it")
    p.add_argument("--api-cert", metavar="CERT.pem", help="serve the onboard API over TLS (HTTPS, WSS) with this "
                   "certificate (bt-exec api-cert makes one); with --api-key")
    p.add_argument("--api-key", metavar="KEY.pem", help="the certificate's private key (its owner's only: chmod 600)")
    p.add_argument("--sim", action="store_true", help="start the built-in simulator and fly against it")
    group = p.add_argument_group("the built-in simulator (only with --sim)")
    sim_only: list[argparse.Action] = []  # each refused without --sim (sim_only_problem)

    def sim_option(*flags: str, **kwargs: Any) -> None:
        sim_only.append(group.add_argument(*flags, **kwargs))

    sim_option("--speedup", type=float, default=1.0,
               help="with --sim: simulated seconds per second, 0.01 to 1000")
    sim_option("--sim-fault", action="append", default=[], metavar="KIND:VALUE[@T]",
               help="with --sim: inject a fault (see bt-exec sim --help)")
    sim_option("--sim-autopilot", choices=("ardupilot", "px4"), default="ardupilot",
               help="with --sim: the simulator's personality, ArduCopter or PX4 [%(default)s]")
    sim_option("--sim-param", action="append", default=[], metavar="NAME=VALUE",
               help="with --sim: an ArduCopter parameter at start (e.g. BATT_FS_LOW_ACT=2)")
    sim_option("--sim-home", metavar="LAT,LON,ALT", help="with --sim: the simulator's home")
    sim_option("--sim-sysid", type=int, metavar="N", help="with --sim: the simulator's MAVLink system id [1]")
    sim_option("--sim-trace", metavar="FILE.jsonl", help="with --sim: the simulator's message trace")
    sim_option("--sim-args", default="", metavar="'OPTIONS'",
               help="with --sim: more of bt-exec sim's own options, e.g. '--gps-delay 5 --prearm 40 --capacity "
                    "100' (bt-exec sim --help)")
    sim_option("--sim-seed", type=int, metavar="N",
               help="with --sim: the seed of the simulator's random faults (loss, garbage, duplicates)")
    sim_option("--sim-clock", choices=("machine", "stepped"), default="machine",
               help="with --sim: fly on the machine's clock (the simulator in a child process, --speedup), or "
                    "on one stepped simulated clock shared with the simulator in this process: as fast as the "
                    "CPU allows, and the same seed flies the same flight [%(default)s]")
    p.add_argument("--time-limit", type=positive_seconds, metavar="S",
                   help="stop the run (as SIGTERM would) after S seconds of its clock (simulated seconds with "
                        "--sim-clock stepped); on_stop then says what a flying vehicle is commanded")
    p.set_defaults(sim_only=tuple(sim_only))
    verbosity(p)
    return p


def sim_only_problem(args: argparse.Namespace) -> str | None:
    """Without --sim, the first simulator-only option given ("--speedup needs --sim"), or None: ignored, it
    would fly the real aircraft on the mission's port while its user thinks they fly the simulator."""
    if args.sim:
        return None
    for action in args.sim_only:
        if getattr(args, action.dest) != action.default:
            return (f"{action.option_strings[0]} needs --sim (an option of the built-in simulator; without --sim "
                    f"the run connects to the aircraft)")
    return None


def flight_options(args: argparse.Namespace) -> FlightOptions:
    """The options of ``bt-exec run`` a flight takes, less the onboard API's (checked later: api_options); the
    simulator's are the CLI's own: it starts the simulator."""
    return FlightOptions(
        connect=args.connect, baud=args.baud, tick_hz=args.tick_hz, log=args.log, tlog=args.tlog,
        signing_key=key_of(args), resume=args.resume, watch=args.watch, verbose=bool(args.verbose),
        time_limit_s=args.time_limit,
        clock_scale=args.speedup if args.sim and args.sim_clock != "stepped" else 1.0, stop_on_signals=True)


def run(args: argparse.Namespace) -> int:
    problem = sim_only_problem(args)
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        mission = load_mission(args.mission, leaves())
    except Problems as exc:
        return report_problems(exc)
    for note in mission.notes:  # what `check` prints as notes: points merged, rows not used
        log.warning("%s", note)
    options = flight_options(args)
    try:
        context = flight_context(mission, options.resume, options.log)
    except Problems as exc:
        return report_problems(exc)
    done = nothing_left(context, options.resume)
    if done is not None:
        _print_result(done, args.json)
        return done.exit_code
    for name, given in (("--log", args.log), ("--tlog", args.tlog)):
        problem = given and unwritable(given.replace("{time}", "x"), name)
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    try:
        options = dataclasses.replace(options, api=api_options(args.api, args.api_token, args.api_cert, args.api_key))
    except ValueError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    sim: Any = None
    if args.sim:
        try:
            sim = start_simulator(mission, args)
        except ValueError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except SystemExit:  # the simulator's parser has said what it could not take
            return EXIT_BAD_INPUT
        options = dataclasses.replace(options, connect=sim.url)
    stepped = sim if args.sim and args.sim_clock == "stepped" else None
    try:
        try:
            end = Flight(mission, options, stepped, context).fly()
        except FlightError as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return exc.exit_code
        _print_result(end, args.json)
        return end.exit_code
    finally:
        if stepped is not None:
            stepped.close()
        elif sim is not None:
            sim.stop()


def start_simulator(mission: Mission, args: argparse.Namespace) -> Any:
    """The built-in simulator ``--sim`` and its options ask for, started: a child process on the machine's
    clock (SimProcess), or in this process on the stepped clock (SteppedFlight); ValueError says what is wrong
    with its options (SystemExit: the simulator's own parser has said it)."""
    from executive.campaign.stepped import sim_home_problem
    from executive.sim.cli import SPEEDUP_PORT, SYSID_PORT, parse_home
    from executive.sim.process import SimProcess
    for name, check, given in (("--speedup", SPEEDUP_PORT.check, args.speedup),
                               ("--sim-sysid", SYSID_PORT.check, args.sim_sysid),
                               ("--sim-home", parse_home, args.sim_home)):
        try:
            if given is not None:
                check(given)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    problem = sim_home_problem(mission, args.sim_home)
    if problem:
        raise ValueError(problem)
    sim_args = ["--speedup", str(args.speedup), "--autopilot", args.sim_autopilot]
    sim_args += ["--sysid", str(args.sim_sysid)] if args.sim_sysid is not None else []
    if args.signing_key is not None:  # the simulator signs with the same key, read by its own code
        sim_args += ["--signing-key", args.signing_key.path]
    for f in args.sim_fault:
        sim_args += ["--fault", f]
    for a in args.sim_param:
        sim_args += ["--param", a]
    if args.sim_home:
        sim_args.append(f"--home={args.sim_home}")  # "=": a home south of the equator starts with "-"
    if args.sim_trace:
        sim_args += ["--trace", args.sim_trace]
    import shlex
    try:
        sim_args += shlex.split(args.sim_args)
    except ValueError as exc:
        raise ValueError(f"--sim-args {args.sim_args!r}: {exc}") from None
    if args.sim_seed is not None or args.sim_clock == "stepped":
        sim_args += ["--seed", str(args.sim_seed or 0)]
    if args.sim_clock == "stepped":
        problem = ("--speedup: the stepped clock runs as fast as the CPU allows" if args.speedup != 1.0
                   else "--api: the onboard API is not served on the stepped clock" if args.api else None)
        if problem:
            raise ValueError(problem)
        from executive.campaign.stepped import SteppedFlight
        try:
            return SteppedFlight(sim_args[2:], args.time_limit)  # less --speedup
        except OSError as exc:
            raise ValueError(str(exc)) from None
    try:
        return SimProcess(sim_args)
    except RuntimeError as exc:
        raise ValueError(str(exc)) from None


def api_options(api: str | None, token_file: str | None, cert: str | None = None,
                key: str | None = None) -> ApiOptions | None:
    """Where ``--api`` / ``--api-token`` serve the onboard API (checked before anything connects), or None
    without --api; raises ValueError with what cannot be served. ``cert`` and ``key``: the API over TLS (HTTPS,
    WSS), the server's context."""
    tls = None
    if cert or key:
        from executive.api.tls import serving_context
        tls = serving_context(api, cert, key)  # TlsError is a ValueError
    if token_file and not api:
        raise ValueError("--api-token needs --api HOST:PORT")
    if not api:
        return None
    from importlib.util import find_spec
    if find_spec("aiohttp") is None:
        raise ValueError("--api: the onboard API is served with aiohttp, not installed: "
                         ".venv/bin/pip install -e '.[api]'")
    from executive.api.fields import Bind, read_token
    try:
        bind = Bind.parse(api)
    except ValueError as exc:
        raise ValueError(f"--api: {exc}") from None
    token = None
    if token_file:
        try:
            token = read_token(token_file)
        except (OSError, ValueError) as exc:
            raise ValueError(f"--api-token: {exc}") from None
    if not bind.loopback and token is None:
        raise ValueError(f"--api {api}: listening beyond loopback needs a token (--api-token FILE)")
    return ApiOptions(api, bind, token, tls)


def _print_result(end: FlightEnd, as_json: bool) -> None:
    print(json.dumps(end.result.summary()) if as_json else end.line)
