"""One flight of a campaign: its mission written into its folder, flown on the stepped clock in this process, its
logs checked; what comes back is one JSON-able record (the folder keeps the rest).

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
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Protocol

import yaml

from executive.campaign.invariants import check_flight
from executive.campaign.schedule import FlightSpec

RESULT = "result.json"


@dataclass(frozen=True)
class CampaignMission:
    """The mission a campaign flies: its file, read once, and what a flight's copy changes."""

    path: Path
    document: dict[str, Any]
    parameters: dict[str, Any]
    random_world: bool  # the mission's PoIs are PoIs (not a mission file flown as it is): a world can replace them

    @classmethod
    def read(cls, path: Path) -> "CampaignMission":
        document = yaml.safe_load(path.read_text(encoding="utf-8"))
        pois = document.get("pois")
        random_world = isinstance(pois, list) or (isinstance(pois, dict) and pois.get("use", "pois") == "pois"
                                                  and "survey" not in pois)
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


def flight_argv(mission_file: Path, spec: FlightSpec, folder: Path, extra: tuple[str, ...] = ()) -> list[str]:
    """``bt-exec`` arguments that fly exactly this flight again, its logs in ``folder``."""
    return ["run", str(mission_file), "--sim", "--sim-clock", "stepped", f"--time-limit={TIME_LIMIT_S:g}",
            *spec.sim_args(), "--json", "--log", str(folder / "flight.jsonl"), "--tlog", str(folder / "flight.tlog"),
            *extra]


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
    def run_argv(self, url: str) -> list[str]: ...
    def time_limit_s(self, simulated_s: float) -> float: ...
    def replay(self, spec: FlightSpec) -> str: ...


def fly(entry: Callable[[list[str]], int], mission: CampaignMission, spec: FlightSpec, folder: Path,
        extra: tuple[str, ...] = (), target: Target | None = None) -> dict[str, Any]:
    """Fly ``spec`` into ``folder`` (made empty first) with ``entry`` (the CLI's: it takes ``bt-exec``'s arguments
    and returns the exit code), on the stepped simulator or against ``target``, and check it; the record
    ``result.json`` keeps. An autopilot that does not start is no flight: the record says so in ``error``."""
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.iterdir():
        shutil.rmtree(old) if old.is_dir() else old.unlink()
    mission_file = mission.write_for(spec, folder, target.parameters if target is not None else None)
    out, err = io.StringIO(), io.StringIO()
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    raised = None
    try:
        with contextlib.ExitStack() as stack:
            if target is None:
                argv = flight_argv(mission_file, spec, folder, extra)
            else:
                try:
                    url = stack.enter_context(target.session(spec, folder))
                except (RuntimeError, OSError, ValueError) as exc:
                    return _not_flown(spec, folder, f"{target.name}: {exc}", target.replay(spec))
                argv = ["run", str(mission_file), *target.run_argv(url),
                        f"--time-limit={target.time_limit_s(TIME_LIMIT_S):g}", "--json", "--log",
                        str(folder / "flight.jsonl"), "--tlog", str(folder / "flight.tlog"), *extra]
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = entry(argv)
    except SystemExit as exc:  # argparse's own exit on a bad option
        code = exc.code if isinstance(exc.code, int) else 2
    except BaseException:  # the executive raised: the flight's first violation, never the campaign's end
        code, raised = -1, traceback.format_exc()
    finally:
        root.handlers[:] = handlers
        root.setLevel(level)
    (folder / "stderr.txt").write_text(err.getvalue() + (raised or ""))
    summary = _summary(out.getvalue())
    check = check_flight(folder, code, summary, raised, mission.parameters, spec)
    record = {"flight": spec.as_json(), "exit_code": code, "summary": summary,
              "violations": [v.as_json() for v in check.violations], "measures": check.measures,
              "command": replay_command(mission_file, spec, extra) if target is None else target.replay(spec),
              "folder": str(folder)}
    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
    return record


def _not_flown(spec: FlightSpec, folder: Path, why: str, command: str) -> dict[str, Any]:
    record: dict[str, Any] = {"flight": spec.as_json(), "exit_code": None, "summary": None, "violations": [],
                              "measures": {}, "error": why, "command": command, "folder": str(folder)}
    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
    return record


def _summary(stdout: str) -> dict[str, Any] | None:
    for line in reversed(stdout.strip().splitlines()):
        try:
            value = json.loads(line)
        except ValueError:
            continue
        if isinstance(value, dict) and "result" in value:
            return value
    return None


def finished(folder: Path) -> dict[str, Any] | None:
    """The record of a flight already flown into ``folder``, or None (also for one its autopilot never let fly)."""
    try:
        record: dict[str, Any] = json.loads((folder / RESULT).read_text())
    except (OSError, ValueError):
        return None
    return None if record.get("error") else record
