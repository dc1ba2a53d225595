"""bt-exec fleet FLEET.yaml: fly a fleet file's work over its vehicles, one executive each (executive.fleet)."""

from __future__ import annotations

import argparse
import json
import logging
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from executive.cli.options import verbosity
from executive.schema.yaml_source import Problems

NAME = "fleet"
LAYER_TOLERANCE_M = 0.5  # an api: vehicle's altitude_m against its layer (both as files say them)
log = logging.getLogger("bt_exec.fleet")

EXIT_BAD_INPUT, EXIT_NO_VEHICLE = 2, 3


def add_parser(sub: Any) -> argparse.ArgumentParser:
    p: argparse.ArgumentParser = sub.add_parser(
        NAME, help="fly a fleet file: its work split over its vehicles, one executive each, re-planned when one "
                   "drops out", allow_abbrev=False)
    p.add_argument("fleet", help="fleet YAML file")
    p.add_argument("--out", metavar="DIR", help="the run folder: each vehicle's mission, token, flight log and "
                   "output, and the coordinator's log (default: a new folder under the system's temp); a folder of "
                   "a run still flying is attached to")
    p.add_argument("--attach", metavar="DIR", help="attach to the flights of an earlier coordinator's run folder "
                   "and go on")
    p.add_argument("--sim", nargs="?", type=int, const=0, metavar="N",
                   help="fly each vehicle (the first N) on a simulator of its own")
    p.add_argument("--sim-fault", action="append", default=[], metavar="K:KIND:VALUE[@T]",
                   help="with --sim: a fault for vehicle K (1..N, or its name), as bt-exec sim --fault takes it, "
                        "or K:EVENT[@T], EVENT battery_low, battery_critical or gps_lost (its value from that "
                        "vehicle's own thresholds)")
    p.add_argument("--speedup", type=float, default=1.0, help="with --sim: simulated seconds per second")
    p.add_argument("--sim-spacing", type=float, metavar="M",
                   help="with --sim: metres between neighbouring simulated homes (default 8)")
    p.add_argument("--json", action="store_true", help="print the fleet summary as one JSON object")
    p.add_argument("--view", metavar="HOST:PORT", help="serve the fleet's live page there")
    p.add_argument("--ready-timeout", type=float, metavar="S",
                   help="wait this long for every executive to find its autopilot (default: the mission's "
                        "connect_timeout_s + 20)")
    verbosity(p)
    return p


def run(args: argparse.Namespace) -> int:
    from executive.fleet.coordinator import READY_SLACK_S, Coordinator
    from executive.fleet.executives import RECORD, Executive, start_executive
    from executive.fleet.file import load_fleet
    from executive.fleet.summary import fleet_summary, summary_lines
    try:
        fleet = load_fleet(args.fleet)
    except Problems as exc:
        for e in exc.errors:
            print(str(e), file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:
        print(f"bt-exec: {args.fleet}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not (0.01 <= args.speedup <= 1000):
        return _bad("--speedup: expected 0.01 to 1000")
    if args.speedup != 1.0 and args.sim is None:
        return _bad("--speedup needs --sim")
    if args.sim_fault and args.sim is None:
        return _bad("--sim-fault needs --sim")
    if args.sim_spacing is not None and (args.sim is None or not 0 < args.sim_spacing <= 1000):
        return _bad("--sim-spacing: expected metres, more than 0 and at most 1000, with --sim")
    attach = Path(args.attach) if args.attach else None
    if attach is None and args.out and (Path(args.out) / RECORD).exists():
        attach = Path(args.out)
    if attach is not None:
        if not (attach / RECORD).exists():
            return _bad(f"--attach {attach}: no run folder of bt-exec fleet there ({RECORD} missing)")
        c = Coordinator(fleet, attach, args.speedup)
        try:
            c.restore()
        except (OSError, ValueError, KeyError) as exc:
            return _bad(f"--attach {attach}: {exc}")
        return _fly(c, args, fleet_summary, summary_lines)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    folder = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix=f"bt-exec-fleet-{stamp}-"))
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return _bad(f"--out {folder}: {exc}")
    vehicles = list(fleet.vehicles)
    sims: list[list[str]] | None = None
    if args.sim is not None:
        n = args.sim or len(vehicles)
        if n > len(vehicles):
            return _bad(f"--sim {n}: {fleet.path} names {len(vehicles)} vehicles")
        from executive.fleet.simulated import simulated_runs
        from executive.sim.vehicle_model import Config
        first = vehicles[0].home or (Config.home_lat, Config.home_lon, Config.home_alt_msl)
        try:
            sims = simulated_runs(n, args.sim_fault, (first[0], first[1], first[2]),
                                  [v.autopilot.value for v in vehicles[:n]], args.speedup, fleet.mission.geofence,
                                  **({"spacing_m": args.sim_spacing} if args.sim_spacing else {}),
                                  names=[v.name for v in vehicles[:n]],
                                  thresholds=[v.parameters for v in vehicles[:n]])
        except ValueError as exc:
            return _bad(str(exc))
        fleet = _first(fleet, n)
    homes: dict[str, tuple[float, float]] = {}
    for k, v in enumerate(fleet.vehicles):
        if sims is not None:
            lat, lon, _ = (float(x) for x in sims[k][1].split("=", 1)[1].split(","))
            homes[v.name] = (lat, lon)
        elif v.home is not None:
            homes[v.name] = (v.home[0], v.home[1])
        elif v.api is not None:
            home, why = _api_start(v)
            if why:
                return _bad(why)
            if home is None:
                return _bad(f"{v.where}: vehicle {v.name}: its onboard API {v.api.url} tells no home yet; give "
                            f"home: [LAT, LON, ALT]")
            homes[v.name] = home
        else:
            return _bad(f"{v.where}: vehicle {v.name}: the allocation needs where it takes off before it "
                        f"connects: home: [LAT, LON, ALT] (or --sim)")
    try:
        pois = list(fleet.work.load().pois)
    except Problems as exc:
        for e in exc.errors:
            print(str(e), file=sys.stderr)
        return EXIT_BAD_INPUT
    c = Coordinator(fleet, folder, args.speedup)
    allocation = c.allocate_work(pois, homes)
    pois = c.pois  # a survey's: its bands' grids, band after band
    if allocation.uncovered:
        for i, why in allocation.uncovered:
            at = f"PoI {i + 1} ({pois[i].lat:.7f}, {pois[i].lon:.7f}): " if i < len(pois) else ""
            print(f"bt-exec: {fleet.path}: {at}{why}", file=sys.stderr)
        print("bt-exec: nothing flown", file=sys.stderr)
        c.close()
        return EXIT_BAD_INPUT
    index = {v.name: k for k, v in enumerate(fleet.vehicles)}

    def launcher(v: Any, route: list[int]) -> Executive | None:
        if v.api is not None:
            return Executive(v.name, v.api.url, str(v.api.token_file) if v.api.token_file else None,
                             ca=str(v.api.ca) if v.api.ca else None, fingerprint=v.api.fingerprint)
        doc = fleet.mission_document(v, [pois[i] for i in route])
        if fleet.work.survey is not None and c.plan["areas"].get(v.name):  # its band, gridded as a survey is
            from executive.fleet.area_split import survey_pois
            doc["pois"] = survey_pois(fleet.work.survey, c.plan["areas"][v.name])
        extra = sims[index[v.name]] if sims is not None else []
        return start_executive(v.name, doc, Path(doc["tree"]), folder, None if sims else v.connection, extra)

    c.launch(launcher)
    timeout = args.ready_timeout or fleet.mission.connection.connect_timeout_s + READY_SLACK_S
    lost = c.wait_ready(timeout)
    if lost:
        c.cancel()
        for t in lost:
            print(f"bt-exec: {fleet.path}: vehicle {t.name} could not be reached: {t.reason}", file=sys.stderr)
        reached = [t for t in c.tracks if t.executive is not None and t not in lost]
        print("bt-exec: no vehicle was released; nothing flew", file=sys.stderr)
        c.close()
        return EXIT_BAD_INPUT if reached else EXIT_NO_VEHICLE
    c.release()
    return _fly(c, args, fleet_summary, summary_lines)


def _fly(c: Any, args: argparse.Namespace, fleet_summary: Any, summary_lines: Any) -> int:
    view = _start_view(c, args.view) if args.view else None
    if args.view and view is None:
        c.close()
        return EXIT_BAD_INPUT
    try:
        c.fly()
    except KeyboardInterrupt:
        print(f"bt-exec: interrupted; the vehicles fly on. Attach again: bt-exec fleet {c.fleet.path} --attach "
              f"{c.folder}", file=sys.stderr)
        return 1
    finally:
        if view is not None:
            view.stop()
    summary = fleet_summary(c)
    c.log.write("summary", f"exit {summary['exit_code']}", summary=summary)
    (c.folder / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
    c.close()
    if args.json:
        print(json.dumps(summary, default=str))
    else:
        print("\n".join(summary_lines(summary)))
    code: int = summary["exit_code"]
    return code


def _start_view(c: Any, bind_text: str) -> Any:
    try:
        from executive.api.fields import Bind
        from executive.fleet.view import FleetView
    except ImportError:
        print("bt-exec: --view: the fleet's live page is not part of this build", file=sys.stderr)
        return None
    try:
        view = FleetView(c.document, Bind.parse(bind_text))
        print(f"bt-exec: the fleet's page: {view.start()}", file=sys.stderr)
    except (ValueError, OSError) as exc:
        print(f"bt-exec: --view {bind_text}: {exc}", file=sys.stderr)
        return None
    return view


def _first(fleet: Any, n: int) -> Any:
    from dataclasses import replace
    return replace(fleet, vehicles=tuple(fleet.vehicles[:n]))


def _api_start(v: Any) -> tuple[tuple[float, float] | None, str | None]:
    """An executive already running (``api:``): where it takes off, and why its altitude is not its layer (its
    mission's altitude_m, as its API tells it; None when it is, or when the API does not answer)."""
    from executive.api.client import ApiClient, ApiError
    try:
        client = ApiClient(v.api.url, token_file=v.api.token_file, timeout_s=5, ca_file=v.api.ca,
                           fingerprint=v.api.fingerprint)
        telemetry, view = client.state().get("telemetry") or {}, client.view()
    except ApiError:
        return None, None
    return _home_of(telemetry), off_layer(v, view)


def _home_of(t: dict[str, Any]) -> tuple[float, float] | None:
    if t.get("home_lat_deg") is not None:
        return float(t["home_lat_deg"]), float(t["home_lon_deg"])
    if t.get("lat_deg") is not None:
        return float(t["lat_deg"]), float(t["lon_deg"])
    return None


def off_layer(v: Any, view: dict[str, Any]) -> str | None:
    """Why an ``api:`` vehicle's executive does not fly on the layer the fleet gives it (None: it does), from its
    API's ``view`` (its mission's parameters). The coordinator cannot change the altitude of a mission already
    running, and the layers are what keeps two vehicles apart in transit."""
    layer = v.parameters.get("altitude_m")
    if not isinstance(layer, (int, float)):
        return None
    flown = (view.get("parameters") or {}).get("altitude_m")
    if not isinstance(flown, (int, float)):
        return (f"{v.where}: vehicle {v.name}: its onboard API {v.api.url} does not tell its altitude_m, so its "
                f"layer ({layer:g} m) cannot be checked: run it with a tree that declares altitude_m")
    if abs(float(flown) - float(layer)) > LAYER_TOLERANCE_M:
        return (f"{v.where}: vehicle {v.name}: its executive flies at altitude_m {float(flown):g} m, but its layer is "
                f"{layer:g} m: start it with altitude_m {layer:g}, or give it parameters: {{altitude_m: "
                f"{float(flown):g}}} in the fleet file (at least layer_m from every other vehicle's)")
    return None


def _bad(text: str) -> int:
    print(f"bt-exec: {text}", file=sys.stderr)
    return EXIT_BAD_INPUT
