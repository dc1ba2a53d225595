"""One flight of a campaign: its mission written into its folder, flown on the stepped clock in this process
(executive.flight.flight.Flight, as ``bt-exec run`` flies it), its logs checked; what comes back is one JSON-able
record (the folder keeps the rest).

A flight's folder holds ``mission.yaml`` (the campaign's mission with this flight's PoIs, when the world is
random), ``pois.csv``, ``flight.jsonl`` (its flight log), ``flight.tlog``, ``stderr.txt`` and, last, ``result.json``:
a folder with a ``result.json`` is a finished flight, which a resumed campaign does not fly again.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import shlex
import shutil
import sys
import traceback
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import yaml

from executive.campaign.invariants import check_flight
from executive.campaign.schedule import FlightSpec
from executive.campaign.stepped import SteppedFlight, sim_home_problem
from executive.flight.flight import Flight, FlightError
from executive.flight.leaves import leaves
from executive.flight.mission_file import load_mission
from executive.flight.options import FlightOptions
from executive.schema import yaml_source
from executive.schema.yaml_source import Problems
from executive.tree.outcome import EXIT_BAD_INPUT

log = logging.getLogger("bt_exec")

RESULT = "result.json"


@dataclass(frozen=True)
class CampaignMission:
    """The mission a campaign flies: its file, read once, and what a flight's copy changes."""

    path: Path
    document: dict[str, Any]
    parameters: dict[str, Any]
    random_world: bool  # the mission's PoIs are PoIs (not a mission file flown as it is): a world can replace them

    @classmethod
    def read(cls, path: Path) -> CampaignMission:
        """The mission, loaded and checked as ``bt-exec run`` loads it (raises Problems, file:line)."""
        from executive.mission.types import PoiUse
        loaded = load_mission(path, leaves())
        document = yaml_source.load(path).plain()  # as written: a flight's copy changes only what it must
        random_world = loaded.pois.use == PoiUse.POIS and loaded.pois.survey is None
        return cls(path.resolve(), document, dict(document.get("parameters") or {}), random_world)

    def write_for(self, spec: FlightSpec, folder: Path, parameters: dict[str, Any] | None = None) -> Path:
        """This flight's copy of the mission in ``folder``: its paths made absolute, its PoIs the world's, and
        ``parameters`` over its own (the vehicle a target flies)."""
        doc = json.loads(json.dumps(self.document))  # a deep copy of plain YAML data
        if parameters:
            doc["parameters"] = {**(doc.get("parameters") or {}), **parameters}
        here = self.path.parent
        doc["tree"] = str((here / doc["tree"]).resolve())
        if isinstance(doc.get("leaves"), list):
            doc["leaves"] = [str((here / x).resolve()) if x.endswith(".py") else x for x in doc["leaves"]]
        if spec.pois is not None:
            (folder / "pois.csv").write_text("lat,lon\n" + "".join(f"{lat},{lon}\n" for lat, lon in spec.pois))
            doc["pois"] = {"file": "pois.csv", "format": "csv"}
        elif isinstance(doc.get("pois"), dict) and "file" in doc["pois"]:
            doc["pois"]["file"] = str((here / doc["pois"]["file"]).resolve())
        target = folder / "mission.yaml"
        target.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
        return target


# A flight still going after this much simulated time is stopped (a pack lasts under half an hour): a flight that
# never ends is a finding (ends_on_ground), never a campaign that never ends.
TIME_LIMIT_S = 3600.0


def replay_command(mission_file: Path, spec: FlightSpec, extra: tuple[str, ...] = ()) -> str:
    """The one command that flies this flight again (its logs beside the working folder)."""
    argv = ["bt-exec", "run", str(mission_file), "--sim", "--sim-clock", "stepped",
            f"--time-limit={TIME_LIMIT_S:g}", *spec.sim_args(), *extra,
            "--log", f"again-{spec.number}.jsonl", "--tlog", f"again-{spec.number}.tlog"]
    return shlex.join(argv)


class Target(Protocol):
    """A real autopilot a flight can fly against instead of the simulator (executive.campaign.sitl_target)."""

    name: str
    parameters: dict[str, Any]  # the mission's parameters for the vehicle it flies (its pack's endurance)

    def session(self, spec: FlightSpec, where: Path) -> contextlib.AbstractContextManager[str]: ...
    def time_limit_s(self, simulated_s: float) -> float: ...
    def replay(self, spec: FlightSpec) -> str: ...


def fly(mission: CampaignMission, spec: FlightSpec, folder: Path, personality: str = "ardupilot",
        target: Target | None = None) -> dict[str, Any]:
    """Fly ``spec`` into ``folder`` (made empty first), on the stepped simulator (its ``personality``: ardupilot
    or px4) or against ``target``, and check it; the record ``result.json`` keeps. An autopilot that does not
    start is no flight: the record says so in ``error``."""
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.iterdir():
        if old.is_dir():
            shutil.rmtree(old)
        else:
            old.unlink()
    mission_file = mission.write_for(spec, folder, target.parameters if target is not None else None)
    extra = ("--sim-autopilot", personality) if personality != "ardupilot" else ()
    err = io.StringIO()
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    _log_into(err)
    raised, summary = None, None
    try:
        with contextlib.ExitStack() as stack, contextlib.redirect_stdout(io.StringIO()), \
                contextlib.redirect_stderr(err):
            if target is None:
                code, summary = _fly(mission_file, spec, folder, personality, None, stack)
            else:
                try:
                    url = stack.enter_context(target.session(spec, folder))
                except (RuntimeError, OSError, ValueError) as exc:
                    return _not_flown(spec, folder, f"{target.name}: {exc}", target.replay(spec))
                code, summary = _fly(mission_file, spec, folder, personality, (url, target), stack)
    except BaseException:  # the executive raised: the flight's first violation, never the campaign's end
        code, raised = -1, traceback.format_exc()
    finally:
        root.handlers[:] = handlers
        root.setLevel(level)
    (folder / "stderr.txt").write_text(err.getvalue() + (raised or ""))
    check = check_flight(folder, code, summary, raised, mission.parameters, spec)
    record = {"flight": spec.as_json(), "exit_code": code, "summary": summary,
              "violations": [v.as_json() for v in check.violations], "measures": check.measures,
              "command": replay_command(mission_file, spec, extra) if target is None else target.replay(spec),
              "folder": str(folder)}
    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
    return record


def _fly(mission_file: Path, spec: FlightSpec, folder: Path, personality: str, sitl: tuple[str, Target] | None,
         stack: contextlib.ExitStack) -> tuple[int, dict[str, Any] | None]:
    """The flight's exit code and summary (None: not flown, said on stderr) through executive.flight, as
    ``bt-exec run`` flies it with the options of :func:`flight_argv` (or a target's)."""
    try:
        loaded = load_mission(mission_file, leaves())
    except Problems as exc:
        for e in exc.errors:
            print(str(e), file=sys.stderr)
        return EXIT_BAD_INPUT, None
    for note in loaded.notes:
        log.warning("%s", note)
    options = FlightOptions(log=str(folder / "flight.jsonl"), tlog=str(folder / "flight.tlog"),
                            time_limit_s=TIME_LIMIT_S, stop_on_signals=True)
    stepped = None
    if sitl is not None:
        url, target = sitl
        options = replace(options, connect=url, time_limit_s=target.time_limit_s(TIME_LIMIT_S))
    else:
        problem = sim_home_problem(loaded, spec.home_text())
        if problem:
            print(f"bt-exec: {problem}", file=sys.stderr)
            return EXIT_BAD_INPUT, None
        try:
            stepped = SteppedFlight(spec.simulator_args(personality), TIME_LIMIT_S)
        except SystemExit:  # the simulator's parser has said what it could not take
            return EXIT_BAD_INPUT, None
        except (ValueError, OSError) as exc:
            print(f"bt-exec: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT, None
        stack.callback(stepped.close)
        options = replace(options, connect=stepped.url)
    try:
        end = Flight(loaded, options, stepped).fly()
    except FlightError as exc:
        print(f"bt-exec: {exc}", file=sys.stderr)
        return exc.exit_code, None
    # The summary as the record keeps it: JSON, as ``bt-exec run --json`` prints it.
    summary: dict[str, Any] = json.loads(json.dumps(end.result.summary()))
    return end.exit_code, summary


def _log_into(stream: io.StringIO) -> None:
    """The executive's log lines into ``stream``, as ``bt-exec run`` writes them to stderr (at INFO)."""
    handler = logging.StreamHandler(stream)
    handler.setLevel(logging.INFO)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)-7s %(name)s: %(message)s", "%H:%M:%S"))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(logging.INFO)
    logging.getLogger("pymavlink").setLevel(logging.WARNING)


def _not_flown(spec: FlightSpec, folder: Path, why: str, command: str) -> dict[str, Any]:
    record: dict[str, Any] = {"flight": spec.as_json(), "exit_code": None, "summary": None, "violations": [],
                              "measures": {}, "error": why, "command": command, "folder": str(folder)}
    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
    return record


def finished(folder: Path) -> dict[str, Any] | None:
    """The record of a flight already flown into ``folder``, or None (also for one its autopilot never let fly)."""
    try:
        record: dict[str, Any] = json.loads((folder / RESULT).read_text())
    except (OSError, ValueError):
        return None
    return None if record.get("error") else record
