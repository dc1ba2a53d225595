"""bt-exec run MISSION.yaml (and bt-exec MISSION.yaml): fly a mission."""

from __future__ import annotations

import argparse
import json
import logging
import signal
import sys
import threading
from types import FrameType
from typing import Any

from executive.api import DEFAULT_BIND
from executive.cli.connection import (
    link_config,
    open_link,
    wrong_autopilot,
)
from executive.cli.inputs import leaves, report_problems
from executive.cli.options import (
    BAUD_PORT,
    connection_url,
    positive_seconds,
    signing_option,
    verbosity,
)
from executive.cli.paths import flight_log_path, unwritable
from executive.schema.clock import monotonic
from executive.schema.ports import option
from executive.schema.yaml_source import Problems, SchemaError
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.flight_log import JsonLinesLog
from executive.tree.loader.mission_file import TICK_HZ_PORT, Mission, load_mission
from executive.tree.outcome import EXIT_BAD_INPUT, EXIT_COMPLETED, EXIT_NO_LINK, LinkTally, Outcome, RunResult
from executive.tree.runner import Runner
from executive.vehicle.mavlink_vehicle import Vehicle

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
    try:
        args.context = mission_context(mission, args.resume)
    except Problems as exc:
        return report_problems(exc)
    if args.log and not args.resume and "{time}" not in args.log:
        from dataclasses import replace

        from executive.review.resume import read_changed
        changed = read_changed(args.log, mission.name)
        if changed is not None:
            log.info("the last flight of %s (%s) ended in the air after its mission changed: in the air, the run "
                     "attaches to that mission", mission.name, changed.log)
            args.context = replace(args.context, changed_in_flight=changed)
    if args.context.document is not None and not args.context.document.pois and args.resume:
        ctx = args.context
        result = RunResult(Outcome.COMPLETED, f"every PoI was reached by the flight of {args.resume}: nothing "
                                              f"left to fly", pois_done=ctx.done_before, resumed_from=ctx.resumed_from)
        _print_result(result.summary(), result.line(), args)
        return EXIT_COMPLETED
    for name, given in (("--log", args.log), ("--tlog", args.tlog)):
        problem = given and unwritable(given.replace("{time}", "x"), name)
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    problem = api_problem(args)
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    sim: Any = None
    args.stepped = None
    if args.sim:
        from executive.sim.cli import SPEEDUP_PORT, SYSID_PORT, parse_home
        from executive.sim.process import SimProcess
        for name, check, given in (("--speedup", SPEEDUP_PORT.check, args.speedup),
                                   ("--sim-sysid", SYSID_PORT.check, args.sim_sysid),
                                   ("--sim-home", parse_home, args.sim_home)):
            try:
                if given is not None:
                    check(given)
            except ValueError as exc:
                print(f"bt-exec: {name}: {exc}", file=sys.stderr)
                return EXIT_BAD_INPUT
        problem = sim_home_problem(mission, args.sim_home)
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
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
            print(f"bt-exec: --sim-args {args.sim_args!r}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        if args.sim_seed is not None or args.sim_clock == "stepped":
            sim_args += ["--seed", str(args.sim_seed or 0)]
        if args.sim_clock == "stepped":
            problem = ("--speedup: the stepped clock runs as fast as the CPU allows" if args.speedup != 1.0
                       else "--api: the onboard API is not served on the stepped clock" if args.api else None)
            if problem:
                print(f"bt-exec: {problem}", file=sys.stderr)
                return EXIT_BAD_INPUT
            from executive.campaign.stepped import SteppedFlight
            try:
                sim = args.stepped = SteppedFlight(sim_args[2:], args.time_limit)  # less --speedup
            except SystemExit:  # the simulator's parser has said what it could not take
                return EXIT_BAD_INPUT
            except (ValueError, OSError) as exc:
                print(f"bt-exec: {exc}", file=sys.stderr)
                return EXIT_BAD_INPUT
        else:
            try:
                sim = SimProcess(sim_args)
            except RuntimeError as exc:
                print(f"bt-exec: {exc}", file=sys.stderr)
                return EXIT_BAD_INPUT
        args.connect = sim.url
    try:
        return _run_mission(mission, args)
    finally:
        if sim is not None:
            sim.close() if args.stepped is not None else sim.stop()


def sim_home_problem(mission: Mission, sim_home: str | None) -> str | None:
    """Why the simulator's home (``--sim-home``, else its own) cannot be the take-off point of ``mission``: inside
    an exclusion zone or outside an inclusion zone (said before the simulator starts), or None."""
    from executive.mission.limits import takeoff_problem
    from executive.sim.cli import parse_home
    from executive.sim.vehicle_model import Config
    lat, lon = parse_home(sim_home)[:2] if sim_home else (Config.home_lat, Config.home_lon)
    problem = takeoff_problem((lat, lon), mission.geofence)
    if problem is None:
        return None
    given = f"--sim-home {sim_home}" if sim_home else "the simulator's home; --sim-home LAT,LON,ALT sets another"
    return f"{mission.path}: {problem}: {given}"


def api_problem(args: argparse.Namespace) -> str | None:
    """Why ``--api`` / ``--api-token`` cannot be served (checked before anything connects), or None; on
    success ``args.api_bind`` and ``args.api_token_text`` hold them."""
    args.api_bind, args.api_token_text = None, None
    args.api_tls = None
    if args.api_cert or args.api_key:  # the API over TLS (HTTPS, WSS): the server's context
        from executive.api.tls import TlsError, serving_context
        try:
            args.api_tls = serving_context(args.api, args.api_cert, args.api_key)
        except TlsError as exc:
            return str(exc)
    if args.api_token and not args.api:
        return "--api-token needs --api HOST:PORT"
    if not args.api:
        return None
    from importlib.util import find_spec
    if find_spec("aiohttp") is None:
        return "--api: the onboard API is served with aiohttp, not installed: .venv/bin/pip install -e '.[api]'"
    from executive.api.fields import Bind, read_token
    try:
        args.api_bind = Bind.parse(args.api)
    except ValueError as exc:
        return f"--api: {exc}"
    if args.api_token:
        try:
            args.api_token_text = read_token(args.api_token)
        except (OSError, ValueError) as exc:
            return f"--api-token: {exc}"
    if not args.api_bind.loopback and args.api_token_text is None:
        return f"--api {args.api}: listening beyond loopback needs a token (--api-token FILE)"
    return None


def tree_diagram(mission: Mission) -> Any:
    """The mission's tree as ``bt-exec render`` draws it (its dot text and node ids), for the live view and the
    flight log's header (``bt-exec view``); dot itself runs only when a viewer asks."""
    from executive.review.render import diagram
    from executive.tree.loader.build import resolved
    root = resolved(mission.tree, mission.parameters, mission.registry)
    return diagram(root, mission.registry, f"{mission.name} ({mission.path.name})", str(mission.tree.path))


def _start_api(mission: Mission, args: argparse.Namespace, runner: Runner, link_info: Any) -> Any:
    """The onboard API for this run, listening (or None without --api); raises OSError for a port in use."""
    if args.api_bind is None:
        return None
    from executive.api.server import ApiServer
    from executive.api.state import FlightState
    state = FlightState(mission.name, dict(mission.tree.inputs), mission.parameters, mission.geofence.as_json(),
                        tree_diagram(mission))
    state.read_key = blackboard.read
    state.link_info = link_info
    server = ApiServer(state, runner.inbox, args.api_bind, args.api_token_text, tls=args.api_tls)
    runner.add_view(state)
    server.start()
    return server


def mission_context(mission: Mission, resume: str | None) -> MissionContext:
    """The mission as the runner gets it; with ``resume`` (a flight log), less the PoIs that flight reached
    (raises Problems when the log is no flight of this mission's PoIs)."""
    from dataclasses import replace

    from executive.mission.types import PoiUse, poi_digest
    document = mission.document
    digest = poi_digest(document.pois) if document is not None else None
    base = MissionContext(mission.name, mission.pois, dict(mission.parameters), document, pois_digest=digest,
                          geofence=mission.geofence, autopilot_fence=mission.autopilot_fence)
    if resume is None:
        return base
    from executive.review.resume import read_reached
    reached = read_reached(resume)
    where = f"{reached.log}"
    if document is None or (mission.pois.use == PoiUse.MISSION and document.is_mission):
        raise Problems([SchemaError(f"{mission.path}", "--resume flies PoIs left out of a route: a mission "
                                                       "file flown as it is (use: mission) cannot resume")])
    if reached.mission != mission.name:
        raise Problems([SchemaError(where, f"a flight of mission {reached.mission!r}, not {mission.name!r}")])
    if reached.pois_digest != digest:
        raise Problems([SchemaError(where, f"the flight's PoIs are not {mission.name}'s PoIs now (the PoI file "
                                           f"changed since?): resume needs the same PoIs")])
    done = set(reached.done)
    numbers = tuple(n for n in range(1, len(document.pois) + 1) if n not in done)
    left = tuple(document.pois[n - 1] for n in numbers)
    log.warning("resuming after %s%s: PoI%s %s reached; flying the %d of %d left: %s", reached.log,
                "" if reached.ended else " (it has no summary: from its last progress)",
                "s" if len(done) != 1 else "", _ranges(sorted(done)) or "none", len(left), len(document.pois),
                _ranges(list(numbers)) or "none")
    return replace(base, document=replace(document, pois=left), poi_numbers=numbers,
                   done_before=tuple(sorted(done)), resumed_from=str(reached.log))


def _ranges(numbers: list[int]) -> str:
    """1, 2, 3, 5, 7, 8 -> "1-3, 5, 7-8"."""
    out: list[str] = []
    for n in numbers:
        if out and n == int(out[-1].split("-")[-1]) + 1:
            out[-1] = f"{out[-1].split('-')[0]}-{n}"
        else:
            out.append(str(n))
    return ", ".join(out)


def _run_mission(mission: Mission, args: argparse.Namespace) -> int:
    from executive.mavlink.link import LinkError
    try:
        config = link_config(mission.connection, args)
    except OSError as exc:
        print(f"bt-exec: --tlog {args.tlog}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not config.url:
        print(f"bt-exec: {mission.path}: no connection url; give --connect URL", file=sys.stderr)
        return EXIT_BAD_INPUT
    log_file = None
    if args.log:  # opened before connecting: a path that cannot be written is exit 2, nothing sent
        try:
            log_path = flight_log_path(args.log)
            log_file = open(log_path, "x", buffering=1 if args.stepped is None else -1)  # as the tlog (link.open)
        except OSError as exc:
            print(f"bt-exec: --log {args.log}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        log.info("flight log: %s", log_path)
    started = monotonic()
    try:
        link = open_link(config, args.stepped)
    except LinkError as exc:
        if log_file is not None:
            log_file.close()
        return _no_link(str(exc), args, started, exc.bad_frames)
    wrong = wrong_autopilot(mission, link)
    if wrong:
        link.close()
        if log_file is not None:
            log_file.close()
        print(f"bt-exec: {wrong}", file=sys.stderr)
        return EXIT_BAD_INPUT
    link.request_streams()
    jsonl = None
    try:
        blackboard.reset()
        root = mission.build()
        ctx = args.context
        if log_file is not None:
            drawn = tree_diagram(mission)
            jsonl = JsonLinesLog(log_file, {"diagram": {"source": drawn.source, "ids": drawn.ids}})
        view = None
        if args.watch:
            from executive.review.watch import LiveView
            view = LiveView.for_terminal(sys.stdout)
            if view is None:
                log.warning("--watch needs a terminal on stdout; no live view")
            elif not args.verbose:  # the view says what the INFO lines would; keep stderr to warnings
                for handler in logging.getLogger().handlers:
                    handler.setLevel(max(handler.level, logging.WARNING))
        def close_link() -> LinkTally:
            link.close()
            counts = link.signing_counts()
            return LinkTally(link.bad_frames, counts.as_dict() if counts is not None else None)

        runner = Runner(root, link.store.snapshot, Vehicle(link), ctx, args.tick_hz or mission.tick_hz,
                        jsonl=jsonl, view=view, on_stop=mission.on_stop, stop_action=mission.stop_action(),
                        close_link=close_link, inputs=mission.tree.inputs,
                        wait=args.stepped.wait if args.stepped is not None else None)
        try:
            api = _start_api(mission, args, runner, lambda: _signing(link))
        except OSError as exc:
            print(f"bt-exec: --api {args.api}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        limit = None
        if args.stepped is not None:
            args.stepped.on_limit = runner.request_stop
        elif args.time_limit is not None:
            limit = threading.Timer(args.time_limit, runner.request_stop,
                                    (f"the run did not end within {args.time_limit:g} s",))
            limit.daemon = True
            limit.start()
        link.store.on_safety_change = runner.wake.set
        link.on_protocol_event = runner.wake.set

        def on_signal(signum: int, frame: FrameType | None) -> None:
            runner.request_stop(f"stopped by {signal.Signals(signum).name}")

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
        try:
            result = runner.run()
        finally:
            if limit is not None:
                limit.cancel()
            if api is not None:
                api.stop()
    finally:
        link.close()
        if log_file is not None and not log_file.closed:  # the run raised: keep what it logged
            if jsonl is not None:
                jsonl.close()  # and unhooks its event handlers
            else:
                log_file.close()
    if args.sim and args.stepped is None:
        result = on_flight_clock(result, args.speedup)
    _print_result(result.summary(), result.line(), args)
    return result.exit_code


def on_flight_clock(result: RunResult, speedup: float) -> RunResult:
    """The summary's durations in the flight's own seconds: the built-in simulator's clock runs ``speedup`` times
    the machine's from the first message it hears (executive.sim.autopilot), the runner's is the machine's."""
    from dataclasses import replace
    return replace(result, duration_s=result.duration_s * speedup,
                   upload_s=None if result.upload_s is None else result.upload_s * speedup)


def _signing(link: Any) -> dict[str, Any]:
    counts = link.signing_counts()
    return {"signing": counts is not None, "counts": counts.as_dict() if counts is not None else None}


def _no_link(reason: str, args: argparse.Namespace, started: float, bad_frames: int = 0) -> int:
    result = RunResult(Outcome.NO_LINK, reason, duration_s=monotonic() - started, bad_frames=bad_frames)
    _print_result(result.summary(), f"no link: {reason}", args)
    return EXIT_NO_LINK


def _print_result(summary: dict[str, Any], line: str, args: argparse.Namespace) -> None:
    if args.json:
        print(json.dumps(summary))
    else:
        print(line)
