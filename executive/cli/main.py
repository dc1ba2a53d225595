"""``bt-exec``: run, check, sim, upload, download, show, plan."""

from __future__ import annotations

import argparse
import json
import logging
import os
import signal
import sys
import time
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive import __version__
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import (
    DEFAULT_TIMEOUTS,
    TIMEOUT_PORTS,
    MissionDownload,
    MissionUpload,
    RefusedTransfer,
)
from executive.mavlink.telemetry import Snapshot
from executive.schema.ports import Port, option
from executive.schema.yaml_source import Problems
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.loader import CONNECTION_PORTS, TICK_HZ_PORT, ConnectionSettings, Mission, load_any, load_mission
from executive.tree.registry import LeafRegistry
from executive.tree.runner import (
    EXIT_ABORTED,
    EXIT_BAD_INPUT,
    EXIT_COMPLETED,
    EXIT_NO_LINK,
    JsonLinesLog,
    Runner,
    RunResult,
)
from executive.vehicle.mavlink_vehicle import Vehicle

if TYPE_CHECKING:  # the link (and pymavlink's mavutil, and numpy with it) loads only for commands that connect
    from executive.mavlink.link import LinkConfig, MavlinkLink
    from executive.mavlink.signing import KeyFile


log = logging.getLogger("bt_exec")
COMMANDS = ("run", "check", "sim", "upload", "download", "show", "plan", "render", "ports", "replay", "report",
            "setup-signing")
Transfer = MissionUpload | MissionDownload | RefusedTransfer


def leaves() -> LeafRegistry:
    """The registry of leaves the loader builds trees from (the CLI is what knows ``behaviours``)."""
    from behaviours import leaf_registry
    return leaf_registry()


def _setup_logging(verbose: int, quiet: int) -> None:
    """stderr at the asked verbosity; the loggers themselves at INFO at least, so that the flight log's
    events (executive.tree.runner.EVENT_LOGGERS) are kept whatever stderr shows."""
    level = max(logging.DEBUG, logging.INFO - 10 * verbose + 10 * quiet)
    handler = logging.StreamHandler(sys.stderr)
    handler.setLevel(level)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)-7s %(name)s: %(message)s", "%H:%M:%S"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(min(level, logging.INFO))
    # pymavlink's signing logs every new stream and every refused signature at INFO; the link counts them.
    logging.getLogger("pymavlink").setLevel(max(level, logging.WARNING))


def _report(problems: Problems) -> int:
    for e in problems.errors:
        print(str(e), file=sys.stderr)
    return EXIT_BAD_INPUT


def _connection(settings: ConnectionSettings, args: argparse.Namespace) -> LinkConfig:
    from executive.mavlink.link import LinkConfig
    url = getattr(args, "connect", None) or settings.url or ""
    baud = getattr(args, "baud", None) or settings.baud
    tlog = getattr(args, "tlog", None)
    return LinkConfig(url=url, baud=baud, source_system=settings.source_system,
                      source_component=settings.source_component, target_system=settings.target_system,
                      link_timeout_s=settings.link_timeout_s, streams=False,
                      tlog=str(flight_log_path(tlog, suffix=".tlog")) if tlog else None,
                      signing_key=_key_of(args))


def _open(config: LinkConfig, connect_timeout_s: float) -> MavlinkLink:
    from executive.mavlink.link import LinkError, MavlinkLink
    link = MavlinkLink(config)
    link.open()
    log.info("waiting up to %g s for an autopilot on %s", connect_timeout_s, config.url)
    if not link.wait_autopilot(connect_timeout_s):
        counts, bad = link.signing_counts(), link.bad_frames
        link.close()
        why = counts.why_no_link() if counts is not None else None
        if why is None and bad:
            why = (f"{bad} bad frames: a wrong baud rate, or an autopilot that signs its messages "
                   f"(give its key with --signing-key)")
        raise LinkError(f"no autopilot heartbeat on {config.url} within {connect_timeout_s:g} s"
                        + (f": {why}" if why else ""))
    return link


# -- run ---------------------------------------------------------------------
def _unwritable(path: str | Path, option_name: str) -> str | None:
    """Why an output file cannot be written where it is named, or None: checked before anything connects."""
    target = Path(path)
    folder = target.parent if not str(path).endswith("/") else target
    while not folder.exists() and folder != folder.parent and str(path).endswith("/"):
        folder = folder.parent  # a log folder is made if missing: its nearest existing parent must be writable
    if not folder.is_dir():
        return f"{option_name} {path}: no folder {folder}"
    if not os.access(folder, os.W_OK):
        return f"{option_name} {path}: cannot write in {folder}"
    if target.is_dir() and not str(path).endswith("/") and option_name not in ("--log", "--tlog"):
        return f"{option_name} {path}: is a folder; expected a file name"
    return None


def cmd_run(args: argparse.Namespace) -> int:
    try:
        mission = load_mission(args.mission, leaves())
    except Problems as exc:
        return _report(exc)
    for note in mission.notes:  # what `check` prints as notes: points merged, rows not used
        log.warning("%s", note)
    for name, given in (("--log", args.log), ("--tlog", args.tlog)):
        problem = given and _unwritable(given.replace("{time}", "x"), name)
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT
    sim = None
    if args.sim:
        from executive.sim.cli import SPEEDUP_PORT, parse_home
        from executive.sim.process import SimProcess
        for name, check, given in (("--speedup", SPEEDUP_PORT.check, args.speedup),
                                   ("--sim-home", parse_home, args.sim_home)):
            try:
                if given is not None:
                    check(given)
            except ValueError as exc:
                print(f"bt-exec: {name}: {exc}", file=sys.stderr)
                return EXIT_BAD_INPUT
        sim_args = ["--speedup", str(args.speedup), "--autopilot", args.sim_autopilot]
        if args.signing_key is not None:  # the simulator signs with the same key, read by its own code
            sim_args += ["--signing-key", args.signing_key.path]
        for f in args.sim_fault:
            sim_args += ["--fault", f]
        for a in args.sim_param:
            sim_args += ["--param", a]
        if args.sim_home:
            sim_args += ["--home", args.sim_home]
        if args.sim_trace:
            sim_args += ["--trace", args.sim_trace]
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
            sim.stop()


def _run_mission(mission: Mission, args: argparse.Namespace) -> int:
    from executive.mavlink.link import LinkError
    try:
        config = _connection(mission.connection, args)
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
            log_file = open(log_path, "x", buffering=1)
        except OSError as exc:
            print(f"bt-exec: --log {args.log}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        log.info("flight log: %s", log_path)
    started = time.monotonic()
    try:
        link = _open(config, mission.connection.connect_timeout_s)
    except LinkError as exc:
        if log_file is not None:
            log_file.close()
        return _no_link(str(exc), args, started)
    wrong = _wrong_autopilot(mission, link)
    if wrong:
        link.close()
        if log_file is not None:
            log_file.close()
        print(f"bt-exec: {wrong}", file=sys.stderr)
        return EXIT_BAD_INPUT
    link.request_streams()
    try:
        blackboard.reset()
        root = mission.build()
        ctx = MissionContext(mission.name, mission.pois, dict(mission.parameters))
        jsonl = None
        if log_file is not None:
            jsonl = JsonLinesLog(log_file)
        view = None
        if args.watch:
            from executive.review.watch import LiveView
            view = LiveView.for_terminal(sys.stdout)
            if view is None:
                log.warning("--watch needs a terminal on stdout; no live view")
            elif not args.verbose:  # the view says what the INFO lines would; keep stderr to warnings
                for handler in logging.getLogger().handlers:
                    handler.setLevel(max(handler.level, logging.WARNING))
        runner = Runner(root, link.store.snapshot, Vehicle(link), ctx, args.tick_hz or mission.tick_hz,
                        jsonl=jsonl, view=view, on_stop=mission.on_stop, stop_action=mission.stop_action())
        link.store.on_safety_change = runner.wake.set
        link.on_protocol_event = runner.wake.set

        def on_signal(signum: int, frame: FrameType | None) -> None:
            runner.request_stop(f"stopped by {signal.Signals(signum).name}")

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
        result = runner.run()
    finally:
        link.close()
    counts = link.signing_counts()
    if counts is not None:
        result.signing = counts.as_dict()
    _print_result(result.summary(), result.line(), args)
    return result.exit_code


def flight_log_path(given: str, now: float | None = None, suffix: str = ".jsonl") -> Path:
    """Where this flight's JSON-lines log goes; never over an earlier flight's.

    ``{time}`` in the name is the start time (``flight-{time}.jsonl``); a folder
    (existing, or named with a final ``/``) gets ``flight-TIME.jsonl``; a file
    that exists already is kept and the new log goes beside it as ``NAME-TIME.jsonl``.
    """
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    path = Path(given.replace("{time}", stamp))
    if given.endswith("/") or path.is_dir():
        path.mkdir(parents=True, exist_ok=True)
        path = path / f"flight-{stamp}{suffix}"
    if path.exists():
        path = path.with_name(f"{path.stem}-{stamp}{path.suffix}")
    n = 1
    while path.exists():  # two flights in one second
        n += 1
        path = path.with_name(f"{path.stem.rsplit('.', 1)[0]}.{n}{path.suffix}")
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _wrong_autopilot(mission: Mission, link: MavlinkLink) -> str | None:
    """Why this mission must not fly on the autopilot found (its ``autopilot:`` key), or None."""
    if mission.autopilot == "any" or link.flavour == mission.autopilot:
        return None
    return (f"{mission.path}: the mission is for {mission.autopilot} (autopilot: {mission.autopilot}), but the "
            f"autopilot found on {link.config.url} is {link.flavour} (sysid {link.target_system}); nothing was sent")


def _no_link(reason: str, args: argparse.Namespace, started: float) -> int:
    result = RunResult("no_link", reason, EXIT_NO_LINK, duration_s=time.monotonic() - started)
    _print_result(result.summary(), f"no link: {reason}", args)
    return EXIT_NO_LINK


def _print_result(summary: dict[str, Any], line: str, args: argparse.Namespace) -> None:
    if args.json:
        print(json.dumps(summary))
    else:
        print(line)


# -- check -------------------------------------------------------------------
def cmd_check(args: argparse.Namespace) -> int:
    code = 0
    registry = leaves()
    for path in args.files:
        try:
            loaded = load_any(path, registry)
        except Problems as exc:
            _report(exc)
            code = EXIT_BAD_INPUT
            continue
        kind = "mission" if isinstance(loaded, Mission) else "tree"
        print(f"{path}: ok ({kind})")
        if isinstance(loaded, Mission):
            for note in loaded.notes:
                print(f"note: {note}")
            for note in _autopilot_notes(loaded):
                print(f"{path}: note: {note}")
    return code


def _autopilot_notes(mission: Mission) -> list[str]:
    """What an autopilot will not keep of this mission as written (said at check, again at start)."""
    from executive.mavlink.telemetry import FLAVOUR_ARDUPILOT, FLAVOUR_PX4
    from executive.mission.builder import autopilot_notes
    params = _build_params(mission)
    # A mission for any autopilot is noted for the one that keeps least of it (ArduPilot).
    flavour = FLAVOUR_PX4 if mission.autopilot == "px4" else FLAVOUR_ARDUPILOT
    return autopilot_notes(params, flavour) if params else []


# -- replay --------------------------------------------------------------------
def cmd_replay(args: argparse.Namespace) -> int:
    from executive.review.replay import ReplayError, as_json, timeline
    try:
        if args.json:
            print(json.dumps(as_json(Path(args.log))))
            return EXIT_COMPLETED
        header, events, summary = timeline(Path(args.log))
    except ReplayError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if header:
        print(f"{header.get('mission')}: {header.get('pois_source')}")
    for event in events:
        print(event.line())
    if summary is None:
        print("(no summary: the run did not end, or its log was cut short)")
    return EXIT_COMPLETED


def cmd_report(args: argparse.Namespace) -> int:
    from executive.review.replay import ReplayError
    from executive.review.report import ReportError, write_report
    problem = _unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        flight = write_report(Path(args.log), Path(args.output), Path(args.tlog) if args.tlog else None)
    except (ReplayError, ReportError) as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{args.output}: report of {args.log} ({(flight.summary or {}).get('result', 'no result')})")
    return EXIT_COMPLETED


# -- ports ---------------------------------------------------------------------
def cmd_ports(args: argparse.Namespace) -> int:
    """The serial ports pyserial sees, to find the Pixhawk (USB) or the Pi's UART."""
    from serial.tools import list_ports
    found = sorted(list_ports.comports(), key=lambda p: p.device)
    rows = [{"device": p.device, "description": p.description if p.description != "n/a" else "",
             "manufacturer": p.manufacturer, "product": p.product, "serial_number": p.serial_number,
             "vid": p.vid, "pid": p.pid} for p in found]
    if args.json:
        print(json.dumps(rows))
        return EXIT_COMPLETED
    if not rows:
        print("no serial ports found (a Pixhawk on USB is /dev/ttyACM0; the Pi's UART needs enable_uart=1)")
    for r in rows:
        extra = " ".join(str(v) for v in (r["manufacturer"], r["product"]) if v and v not in r["description"])
        print(f"{r['device']} — {r['description'] or 'no description'}" + (f" ({extra})" if extra else ""))
    return EXIT_COMPLETED


# -- render --------------------------------------------------------------------
def cmd_render(args: argparse.Namespace) -> int:
    from executive.review.render import RenderError, diagram, statuses_at
    from executive.tree.loader import resolved
    registry = leaves()
    problem = _unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        loaded = load_any(args.file, registry)
    except Problems as exc:
        return _report(exc)
    if isinstance(loaded, Mission):
        root = resolved(loaded.tree, loaded.parameters, registry)  # the mission's values filled in
        title, root_file = f"{loaded.name} ({loaded.path.name})", str(loaded.tree.path)
    else:
        root = loaded.root  # a tree file alone: its parameters shown as $name
        title, root_file = loaded.path.name, str(loaded.path)
    statuses = None
    try:
        if args.at:
            log_path, _, tick_text = args.at.rpartition(":") if args.at.rpartition(":")[2].isdigit() else (
                args.at, "", "")
            statuses, tick = statuses_at(Path(log_path), int(tick_text) if tick_text else None)
            title += f", tick {tick} of {Path(log_path).name}"
        fmt = diagram(root, registry, title, root_file, statuses).write(Path(args.output))
    except RenderError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{args.output}: {fmt} of {args.file}")
    return EXIT_COMPLETED


# -- plan / show / upload / download ------------------------------------------------
def _leaf_params(mission: Mission, kind: type) -> dict[str, Any] | None:
    """The parameters bound to the first leaf of class ``kind`` in the mission's tree, or None."""
    for name, params in mission.leaves():
        if mission.registry[name] is kind:
            return params
    return None


def _build_params(mission: Mission) -> Any:
    """The mission builder's parameters, as the mission's tree gives them to its BuildMission leaf."""
    from behaviours.build_mission import BuildMission
    params = _leaf_params(mission, BuildMission)
    return BuildMission.build_parameters(params) if params is not None else None


def _route_params(mission: Mission) -> Any:
    from behaviours.plan_route import PlanRoute
    params = _leaf_params(mission, PlanRoute)
    return PlanRoute.route_parameters(params) if params is not None else None


def _mission_flight(mission: Mission, flavour: str | None, start: tuple[float, float] | None,
                    home: tuple[float, float] | None) -> Any:
    """What the mission's tree would upload, from this take-off point (raises ValueError)."""
    from executive.mission.builder import BuildParameters
    from executive.mission.flight_plan import plan_flight
    assert mission.document is not None
    build = _build_params(mission) or BuildParameters(altitude_m=30.0)
    return plan_flight(mission.document, mission.pois.use, build, _route_params(mission), flavour, start, home)


def _upload_document(path: Path, args: argparse.Namespace) -> Any:
    """A PoI or mission file to upload, read and its ``--use`` settled (raises Problems)."""
    from executive.mission.files import read_mission_file
    from executive.schema.yaml_source import SchemaError
    document = read_mission_file(path, args.format)
    args.use = args.use or ("mission" if document.is_mission else "pois")
    if args.use == "mission" and not document.is_mission:
        raise Problems([SchemaError(f"{path}", f"--use mission needs a mission file (QGC WPL or .plan); "
                                               f"this is {document.format}")])
    return document


def _items_for(source: Any, vehicle: Vehicle, snapshot: Snapshot, args: argparse.Namespace) -> list[MissionItem]:
    """The mission items a mission (or a file read by _upload_document) stands for, planned and built by the
    same pure parts as the tree's."""
    from executive.mission.builder import BuildParameters
    from executive.mission.flight_plan import plan_flight
    t = snapshot
    here = (t.lat_deg, t.lon_deg) if t.lat_deg is not None and t.lon_deg is not None and (
        t.lat_deg, t.lon_deg) != (0.0, 0.0) else None
    start = t.home or here
    if start is None:
        log.warning("the autopilot has no home or position yet: the take-off is at 0/0 (\"here\"), the route is "
                    "planned from the first PoI, and no PoI was held to the geofence")
    if isinstance(source, Mission):
        return list(_mission_flight(source, vehicle.flavour, start, t.home).plan.items)
    flight = plan_flight(source, args.use, BuildParameters(altitude_m=args.altitude), None, vehicle.flavour,
                         start, t.home)
    return list(flight.plan.items)


def cmd_show(args: argparse.Namespace) -> int:
    from executive.mission.files import document_as_json, read_mission_file
    path = Path(args.file)
    try:
        if path.suffix in (".yaml", ".yml"):
            document = load_mission(path, leaves()).document
            assert document is not None
        else:
            document = read_mission_file(path, args.format)
    except Problems as exc:
        return _report(exc)
    shown = document_as_json(document)
    if args.json:
        print(json.dumps(shown))
        return EXIT_COMPLETED
    items = shown.get("items")
    print(f"{path}: {document.format}, " + (f"{len(document.items or ())} items, " if items is not None else "")
          + f"{len(document.pois)} PoIs" + (f", {len(document.fence)} fence shapes" if document.fence else "")
          + (f", {len(document.rally)} rally points" if document.rally else ""))
    if document.home is not None:
        print("home  " + _item_line(shown["home"]))  # type: ignore[arg-type]
    if isinstance(items, list):
        for item in items:
            print("      " + _item_line(item))
    else:
        for p in shown["pois"]:  # type: ignore[attr-defined]
            extra = "".join(f" {k} {p[k]}" for k in ("alt", "hold_s", "name", "photo") if p[k] is not None)
            print(f"      {p['lat']:.7f} {p['lon']:.7f}{extra}  ({p['where']})")
    for note in document.notes + document.poi_notes:
        print(f"note: {note}")
    return EXIT_COMPLETED


def _item_line(item: dict[str, Any]) -> str:
    def n(v: float | None, fmt: str = "g") -> str:
        return "nan" if v is None else format(v, fmt)
    params = " ".join(n(v) for v in item["params"])
    where = item["where"].rsplit("/", 1)[-1]
    return (f"{item['name']:<22} {item['frame_name']:<25} {n(item['lat'], '.7f'):>12} {n(item['lon'], '.7f'):>13} "
            f"{n(item['alt']):>8}  [{params}]  ({where})")


def cmd_plan(args: argparse.Namespace) -> int:
    from executive.mavlink.telemetry import FLAVOUR_ARDUPILOT, FLAVOUR_PX4
    from executive.mission.files import SourceItem, item_json, write_mission_file
    try:
        mission = load_mission(args.mission, leaves())
    except Problems as exc:
        return _report(exc)
    assert mission.document is not None
    problem = args.output and _unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    autopilot = args.autopilot or (mission.autopilot if mission.autopilot != "any" else "ardupilot")
    flavour = FLAVOUR_PX4 if autopilot == "px4" else FLAVOUR_ARDUPILOT
    notes = list(mission.notes)
    home_alt = 0.0
    if args.home:
        try:
            parts = [float(v) for v in args.home.split(",")]
            start = (parts[0], parts[1])
            home_alt = parts[2] if len(parts) > 2 else 0.0
        except (ValueError, IndexError):
            print(f"bt-exec: --home {args.home!r}: expected LAT,LON[,ALT]", file=sys.stderr)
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
        flight = _mission_flight(mission, flavour, start, start)
    except ValueError as exc:
        print(f"{mission.path}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    rows = flight.item_rows()
    if args.output:
        home = SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL,
                          (0.0, 0.0, 0.0, 0.0, start[0], start[1], home_alt))
        body = [item for seq, role, item in rows if role != "home"]
        try:
            write_mission_file(args.output, body, home, autopilot, mission.document.fence, mission.document.rally)
        except (ValueError, OSError) as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
    out = {"mission": str(mission.path), "autopilot": autopilot, "take_off": list(start),
           "items": [dict(item_json(item), seq=seq, role=role) for seq, role, item in rows],
           "route": flight.route.summary() if flight.route else None, "notes": notes, "file": args.output}
    if args.json:
        print(json.dumps(out))
        return EXIT_COMPLETED
    for seq, role, item in rows:
        print(f"{seq:4d}  " + _item_line(dict(item_json(item), where=role)))
    if flight.route:
        r = flight.route
        print(f"route: {r.method}, {r.length_m:.0f} m, about {r.flight_time_s / 60:.1f} min and "
              f"{r.battery_needed_pct or 0:.0f} % of the pack; PoI order {' '.join(str(i + 1) for i in r.order)}")
    for note in notes:
        print(f"note: {note}")
    if args.output:
        print(f"{len([r for r in rows if r[1] != 'home'])} items and the home row written to {args.output}")
    return EXIT_COMPLETED


def _wait_standby(link: MavlinkLink, timeout_s: float) -> None:
    """Until HEARTBEAT says STANDBY (or ACTIVE), or ``timeout_s``.

    A booting ArduCopter ignores MISSION_COUNT while it calibrates its
    barometer (MAV_STATE_BOOT / CALIBRATING); sending then costs a timeout.
    """
    ready = (mavlink.MAV_STATE_STANDBY, mavlink.MAV_STATE_ACTIVE)
    end = time.monotonic() + timeout_s
    status = link.store.snapshot().system_status
    if status in ready:
        return
    log.info("waiting up to %g s for the autopilot to report standby", timeout_s)
    while time.monotonic() < end:
        status = link.store.snapshot().system_status
        if status in ready:
            return
        time.sleep(0.02)
    log.warning("autopilot still in state %s after %g s; uploading anyway", status, timeout_s)


def cmd_upload(args: argparse.Namespace) -> int:
    from executive.autopilots.storage import compare_readback, storage_for
    from executive.mavlink.mission_transfer import TransferResult, TransferTimeouts
    from executive.mission.files.checks import Limits, check_document
    path = Path(args.file)
    mission = None
    # The whole mission validates before anything is sent.
    try:
        if path.suffix in (".yaml", ".yml"):
            mission = load_mission(path, leaves())
            source: Any = mission
        else:
            source = _upload_document(path, args)
            errors, notes = check_document(source, args.use, Limits(altitude_m=args.altitude))
            for note in notes:
                log.info("note: %s", note)
            if errors:
                raise Problems(errors)
    except Problems as exc:
        return _report(exc)
    link = _open_for_transfer(args)
    if link is None:
        return EXIT_NO_LINK
    wrong = _wrong_autopilot(mission, link) if mission is not None else None
    if wrong:
        link.close()
        print(f"bt-exec: {wrong}", file=sys.stderr)
        return EXIT_BAD_INPUT
    link.request_streams()
    try:
        vehicle = Vehicle(link)
        _wait_standby(link, args.standby_timeout)
        try:
            items = _items_for(source, vehicle, link.store.snapshot(), args)
        except ValueError as exc:
            print(f"{path}: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        timeouts = TransferTimeouts(args.timeout, args.item_timeout, args.retries)
        bar = sys.stderr.isatty() and not args.json
        up = _finished(vehicle.upload_mission(items, timeouts), "upload", bar)
        out: dict[str, Any] = {"result": str(up.outcome), "items": len(items), "seconds": _r(up.seconds),
                               "verified": False, "verify_s": None}
        if up.detail:
            out["detail"] = up.detail
        ack_lost = up.outcome is TransferResult.TIMEOUT and up.last_item_requested
        if (up.ok or ack_lost) and args.verify:
            down = _finished(vehicle.download_mission(timeouts), "read-back", bar)
            out["verify_s"] = _r(down.seconds)
            mismatch = compare_readback(items, down.items, storage_for(vehicle.flavour)) if down.ok else None
            diff = str(mismatch) if mismatch else (None if down.ok else f"read-back {down.outcome}")
            out["verified"] = diff is None
            if diff:
                out["verify_error"] = diff
            elif ack_lost:
                out["result"] = str(TransferResult.ACCEPTED)
                out["note"] = "final MISSION_ACK never arrived; the read-back is identical"
    finally:
        link.close()
    if args.json:
        print(json.dumps(out))
    else:
        print(f"upload {out['result']}: {out['items']} items in {out['seconds']} s"
              + (f", verified in {out['verify_s']} s" if out["verified"] else ""))
    ok = out["result"] == "accepted" and (out["verified"] or not args.verify)
    return EXIT_COMPLETED if ok else EXIT_ABORTED


def _r(v: float | None) -> float | None:
    return None if v is None else round(v, 4)


def _open_for_transfer(args: argparse.Namespace) -> MavlinkLink | None:
    from executive.mavlink.link import LinkConfig, LinkError
    try:
        return _open(LinkConfig(url=args.connect, baud=args.baud, streams=False, signing_key=_key_of(args)),
                     args.connect_timeout)
    except LinkError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return None


def _finished(transfer: Transfer, what: str = "", bar: bool = False) -> Transfer:
    """Wait for a transfer the reader thread drives; its own timeouts bound the wait. With ``bar`` (stderr
    is a terminal) a progress bar is drawn while it runs."""
    from executive.review.watch import progress_bar
    shown = None
    while not transfer.finished:
        if bar and not isinstance(transfer, RefusedTransfer) and transfer.total:
            now = (transfer.done_items, transfer.total)
            if now != shown:
                sys.stderr.write(f"\r{what} {progress_bar(*now)}")
                sys.stderr.flush()
                shown = now
        time.sleep(0.005)
    if bar and not isinstance(transfer, RefusedTransfer) and transfer.total:
        sys.stderr.write(f"\r{what} {progress_bar(transfer.done_items, transfer.total)}\n")
    return transfer


def cmd_download(args: argparse.Namespace) -> int:
    from executive.autopilots.storage import storage_for
    from executive.mission.files import WRITERS, SourceItem, write_mission_file
    if Path(args.output).suffix.lower() not in WRITERS:
        print(f"bt-exec: {args.output}: expected a name ending {', '.join(WRITERS)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    problem = _unwritable(args.output, "-o")
    if problem:
        print(f"bt-exec: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    link = _open_for_transfer(args)
    if link is None:
        return EXIT_NO_LINK
    try:
        vehicle = Vehicle(link)
        down = _finished(vehicle.download_mission())
        flavour, home_now = vehicle.flavour, link.store.snapshot().home
    finally:
        link.close()
    if not down.ok:
        print(f"download failed: {down.outcome}", file=sys.stderr)
        return EXIT_ABORTED
    items = [SourceItem.from_mission_item(it) for it in down.items]
    home = None
    if storage_for(flavour).home_slot and items:
        home, items = items[0], items[1:]  # ArduPilot's seq 0 is home
    elif home_now is not None:
        home = SourceItem(mavlink.MAV_CMD_NAV_WAYPOINT, mavlink.MAV_FRAME_GLOBAL,
                          (0.0, 0.0, 0.0, 0.0, home_now[0], home_now[1], 0.0))
    autopilot = "px4" if flavour == "px4" else "ardupilot"
    write_mission_file(args.output, items, home, autopilot)
    if args.json:
        print(json.dumps({"result": str(down.outcome), "items": len(down.items), "seconds": _r(down.seconds),
                          "file": args.output}))
    else:
        print(f"{len(down.items)} items written to {args.output}")
    return EXIT_COMPLETED


def cmd_setup_signing(args: argparse.Namespace) -> int:
    """Give the autopilot a signing key (SETUP_SIGNING, as MAVProxy's ``signing setup``), or take it away, and
    see it sign with it. Done over a link the autopilot trusts (USB): the key crosses it in the clear."""
    from executive.mavlink.link import LinkConfig, LinkError
    from executive.mavlink.signing import setup_signing
    if args.remove == (args.signing_key is not None):
        print("bt-exec setup-signing: give --signing-key FILE (the new key) or --remove", file=sys.stderr)
        return EXIT_BAD_INPUT
    current = args.current_key.key if args.current_key is not None else None
    new = None if args.remove else args.signing_key.key
    try:
        link = _open(LinkConfig(url=args.connect, baud=args.baud, streams=False, signing_key=current),
                     args.connect_timeout)
    except LinkError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return EXIT_NO_LINK
    try:
        heard = False
        for _ in range(SETUP_SIGNING_ATTEMPTS):
            link.send(setup_signing(link.mav, link.target_system or 1, link.target_component or 1,
                                    new if new is not None else bytes(32)))
            time.sleep(0.2)  # the autopilot keeps the key before it hears us sign with it
            link.set_signing(new)
            before = link.messages_in
            end = time.monotonic() + args.connect_timeout / SETUP_SIGNING_ATTEMPTS
            # Only a message that verifies with the new key (or, removed, an unsigned one) is taken now.
            while time.monotonic() < end and link.messages_in <= before:
                time.sleep(0.05)
            heard = link.messages_in > before
            if heard:
                break
            link.set_signing(current)
        counts = link.signing_counts()
    finally:
        link.close()
    if not heard:
        print(f"bt-exec setup-signing: the autopilot on {args.connect} did not "
              + ("stop signing" if new is None else "sign with the new key")
              + (f" ({counts})" if counts else ""), file=sys.stderr)
        return EXIT_ABORTED
    print("signing removed: the autopilot sends unsigned messages" if new is None else
          f"signing set up: the autopilot signs with the key from {args.signing_key.path}"
          + (f" ({counts})" if counts else ""))
    return EXIT_COMPLETED


SETUP_SIGNING_ATTEMPTS = 3


# -- argument parsing -----------------------------------------------------------
BAUD_PORT = next(p for p in CONNECTION_PORTS if p.name == "baud")
CONNECT_TIMEOUT_PORT = next(p for p in CONNECTION_PORTS if p.name == "connect_timeout_s")
ALTITUDE_PORT = Port("altitude_m", float, 30.0, "altitude above home", minimum=1.0, maximum=10000.0)
STANDBY_TIMEOUT_PORT = Port("standby_timeout_s", float, 10.0, "wait for standby", minimum=0.0, maximum=3600.0)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bt-exec", allow_abbrev=False,
                                description="Behaviour-tree mission executive for MAVLink "
                                "autopilots. `bt-exec MISSION.yaml` is `bt-exec run MISSION.yaml`.")
    p.add_argument("--version", action="version", version=f"bt-exec {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def common(sp: argparse.ArgumentParser) -> None:
        sp.add_argument("-v", "--verbose", action="count", default=0, help="more log (-vv: debug)")
        sp.add_argument("-q", "--quiet", action="count", default=0, help="less log")

    r = sub.add_parser("run", help="fly a mission", allow_abbrev=False)
    r.add_argument("mission", help="mission YAML file")
    r.add_argument("--connect", metavar="URL", help="pymavlink connection string (overrides the mission's)")
    r.add_argument("--baud", type=option(BAUD_PORT), help="serial baud rate (overrides the mission's)")
    r.add_argument("--tick-hz", type=option(TICK_HZ_PORT),
                   help="tree ticks per second, 0.1 to 1000 (default: the mission's, or 10)")
    r.add_argument("--log", metavar="FILE.jsonl|DIR/",
                   help="one JSON line per tick that changed something; {time} in the name is the start time, "
                        "a folder gets one file per flight, an existing file is never overwritten")
    r.add_argument("--tlog", metavar="FILE.tlog|DIR/",
                   help="a MAVLink telemetry log of every packet, both directions (QGroundControl, Mission "
                        "Planner, MAVExplorer, mavlogdump.py); named as --log is")
    signing_option(r)
    r.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    r.add_argument("--watch", action="store_true",
                   help="a live view in the terminal: the tree with statuses and a status line (not when "
                        "stdout is no terminal)")
    r.add_argument("--sim", action="store_true", help="start the built-in simulator and fly against it")
    r.add_argument("--speedup", type=float, default=1.0,
                   help="with --sim: simulated seconds per second, 0.01 to 1000")
    r.add_argument("--sim-fault", action="append", default=[], metavar="KIND:VALUE[@T]",
                   help="with --sim: inject a fault (see bt-exec sim --help)")
    r.add_argument("--sim-autopilot", choices=("ardupilot", "px4"), default="ardupilot",
                   help="with --sim: the simulator's personality, ArduCopter or PX4 [%(default)s]")
    r.add_argument("--sim-param", action="append", default=[], metavar="NAME=VALUE",
                   help="with --sim: an ArduCopter parameter at start (e.g. BATT_FS_LOW_ACT=2)")
    r.add_argument("--sim-home", metavar="LAT,LON,ALT", help="with --sim: the simulator's home")
    r.add_argument("--sim-trace", metavar="FILE.jsonl", help="with --sim: the simulator's message trace")
    common(r)

    c = sub.add_parser("check", help="validate mission or tree files", allow_abbrev=False)
    c.add_argument("files", nargs="+", metavar="FILE.yaml")
    common(c)

    sh = sub.add_parser("show", help="print the items or PoIs of a file, each with where it came from",
                        allow_abbrev=False)
    sh.add_argument("file", help="a PoI or mission file of any format, or a mission YAML (its PoI file)")
    sh.add_argument("--format", default="auto", choices=tuple(_formats()), help="the file's format [auto]")
    sh.add_argument("--json", action="store_true", help="print it as one JSON object")
    common(sh)

    pl = sub.add_parser("plan", help="the exact items a mission would upload, without connecting", allow_abbrev=False)
    pl.add_argument("mission", help="mission YAML file")
    pl.add_argument("--home", metavar="LAT,LON[,ALT]",
                    help="the take-off point (default: the PoI file's home, else its first PoI); "
                         "write --home=-30.07,-51.11 for a negative latitude")
    pl.add_argument("--autopilot", choices=("ardupilot", "px4"),
                    help="build for this autopilot (default: the mission's, else ardupilot)")
    pl.add_argument("-o", "--output", metavar="FILE.waypoints|FILE.plan",
                    help="write the items for Mission Planner or QGroundControl")
    pl.add_argument("--json", action="store_true", help="print the plan as one JSON object")
    common(pl)

    rp = sub.add_parser("replay", help="the timeline of a flight from its --log file", allow_abbrev=False)
    rp.add_argument("log", metavar="LOG.jsonl")
    rp.add_argument("--json", action="store_true", help="print it as one JSON object")
    common(rp)

    rr = sub.add_parser("report", help="a self-contained HTML report of a flight from its --log (and --tlog)",
                        allow_abbrev=False)
    rr.add_argument("log", metavar="LOG.jsonl")
    rr.add_argument("--tlog", metavar="FILE.tlog", help="the flight's telemetry log, for the track at full rate")
    rr.add_argument("-o", "--output", required=True, metavar="report.html")
    common(rr)

    po = sub.add_parser("ports", help="list the serial ports (to find the Pixhawk or the Pi's UART)",
                        allow_abbrev=False)
    po.add_argument("--json", action="store_true", help="print them as one JSON list")
    common(po)

    rd = sub.add_parser("render", help="draw a mission's (or a tree file's) tree with graphviz", allow_abbrev=False)
    rd.add_argument("file", help="mission or tree YAML")
    rd.add_argument("-o", "--output", required=True, metavar="OUT.svg|png|pdf|dot")
    rd.add_argument("--at", metavar="LOG.jsonl[:TICK]",
                    help="colour every node by its status at that tick of a --log file (default: the last)")
    common(rd)

    sg = sub.add_parser("setup-signing", allow_abbrev=False,
                        help="give the autopilot a MAVLink 2 signing key (SETUP_SIGNING), or remove it")
    sg.add_argument("--connect", required=True, metavar="URL",
                    help="pymavlink connection string: a link the autopilot trusts, such as USB")
    sg.add_argument("--baud", type=option(BAUD_PORT), default=BAUD_PORT.default)
    sg.add_argument("--connect-timeout", type=option(CONNECT_TIMEOUT_PORT), default=CONNECT_TIMEOUT_PORT.default,
                    metavar="S")
    signing_option(sg)
    sg.add_argument("--current-key", type=_signing_key, metavar="FILE",
                    help="the key the autopilot has now, if it already signs")
    sg.add_argument("--remove", action="store_true", help="remove the autopilot's key (SETUP_SIGNING of zeros)")
    common(sg)

    # The simulator is imported only for `bt-exec sim` (main() hands it its own parser).
    sub.add_parser("sim", help="run the simulated autopilot (bt-exec sim --help)", add_help=False)

    timeouts = {port.name: port for port in TIMEOUT_PORTS}
    for name, helptext in (("upload", "upload a mission and read it back"), ("download", "download the mission")):
        u = sub.add_parser(name, help=helptext, allow_abbrev=False)
        if name == "upload":
            u.add_argument("file", help="mission YAML, or a PoI or mission file of any format (bt-exec show)")
            u.add_argument("--altitude", type=option(ALTITUDE_PORT), default=ALTITUDE_PORT.default,
                           help="for a PoI file: altitude (m) above home [30]")
            u.add_argument("--format", default="auto", choices=tuple(_formats()),
                           help="for a file that is not a mission YAML: its format [auto]")
            u.add_argument("--use", choices=("pois", "mission"),
                           help="for a mission file: upload its items as they are (mission, the default) "
                                "or build a mission over its waypoints (pois)")
            u.add_argument("--no-verify", dest="verify", action="store_false", help="skip the read-back")
            u.add_argument("--timeout", type=option(timeouts["timeout_s"]), default=DEFAULT_TIMEOUTS.timeout_s,
                           help="protocol timeout (s) [%(default)s]")
            u.add_argument("--item-timeout", type=option(timeouts["item_timeout_s"]),
                           default=DEFAULT_TIMEOUTS.item_timeout_s, help="per-item timeout (s) [%(default)s]")
            u.add_argument("--retries", type=option(timeouts["retries"]), default=DEFAULT_TIMEOUTS.retries,
                           help="retries [%(default)s]")
            u.add_argument("--standby-timeout", type=option(STANDBY_TIMEOUT_PORT), default=10.0, metavar="S",
                           help="wait this long for the autopilot to report standby before sending [10]")
        else:
            u.add_argument("-o", "--output", required=True, metavar="FILE.waypoints|FILE.plan",
                           help="QGC WPL 110 (.waypoints, .txt) or QGroundControl plan (.plan)")
        u.add_argument("--connect", required=True, metavar="URL", help="pymavlink connection string")
        u.add_argument("--baud", type=option(BAUD_PORT), default=BAUD_PORT.default)
        u.add_argument("--connect-timeout", type=option(CONNECT_TIMEOUT_PORT), default=CONNECT_TIMEOUT_PORT.default,
                       metavar="S")
        signing_option(u)
        u.add_argument("--json", action="store_true", help="print the result as one JSON object")
        common(u)
    return p


def _signing_key(path: str) -> KeyFile:
    """argparse's ``type`` for a key file: read before anything connects; exit 2 with the file's problem."""
    from executive.mavlink.signing import KeyFile, SigningKeyError
    try:
        return KeyFile.read(path)
    except SigningKeyError as exc:
        raise argparse.ArgumentTypeError(str(exc))


def _key_of(args: argparse.Namespace) -> bytes | None:
    given = getattr(args, "signing_key", None)
    return given.key if given is not None else None


def signing_option(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--signing-key", type=_signing_key, metavar="FILE",
                    help="MAVLink 2 signing: a 32-byte key file, or a passphrase on one line (hashed with SHA-256 "
                         "as MAVProxy's `signing setup` does); everything sent is signed, and every incoming "
                         "message that is unsigned or does not verify is dropped and counted")


def _formats() -> list[str]:
    from executive.mission.files import FORMATS
    return list(FORMATS)


def _sim_parser() -> argparse.ArgumentParser:
    from executive.sim.cli import parser
    s = parser()
    s.add_argument("-v", "--verbose", action="count", default=0, help="more log (-vv: debug)")
    s.add_argument("-q", "--quiet", action="count", default=0, help="less log")
    s.set_defaults(command="sim")
    return s


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv.insert(0, "run")
    parser = _sim_parser() if argv and argv[0] == "sim" else _parser()
    if argv and argv[0] == "sim":
        argv = argv[1:]
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return EXIT_BAD_INPUT if exc.code else 0
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    _setup_logging(args.verbose, args.quiet)
    if args.command == "sim":
        from executive.sim.cli import run
        return run(args)
    handler = {"run": cmd_run, "check": cmd_check, "upload": cmd_upload, "download": cmd_download,
               "show": cmd_show, "plan": cmd_plan, "render": cmd_render, "ports": cmd_ports,
               "replay": cmd_replay, "report": cmd_report, "setup-signing": cmd_setup_signing}[args.command]
    try:
        return handler(args)
    except KeyboardInterrupt:  # before the runner's own SIGINT handling is in place
        print("bt-exec: interrupted", file=sys.stderr)
        return EXIT_ABORTED


if __name__ == "__main__":
    sys.exit(main())
