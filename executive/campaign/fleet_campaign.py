"""One mission of a fleet campaign: its world drawn, flown by a target into its folder (the run folder), checked
against the fleet's rules; what comes back is one JSON-able record, and the folder keeps the rest.

A mission's folder is the run folder of FLEET34.md (``coordinator.jsonl``, ``coordinator.json``, each vehicle's
``NAME.tlog``, ``NAME.flight.jsonl``, ...), with ``fleet.yaml`` and ``world.json`` (the world) and, last,
``result.json``: a folder with a ``result.json`` is a finished mission, which a resumed campaign does not fly again.

A target is ``fly_fleet(world, folder, limit_s) -> summary``: the stepped one (executive.campaign.stepped_fleet:
every vehicle and the coordinator on one simulated clock in one process) where it is installed, else the process one
(executive.campaign.fleet_process).
"""

from __future__ import annotations

import importlib
import json
import shlex
import shutil
import tempfile
import traceback
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from executive.campaign.fleet_world import BaseFleet, FleetWorld, draw_mission
from executive.campaign.schedule import FaultClass

RESULT = "result.json"
TIME_LIMIT_S = 3600.0  # simulated seconds: a fleet mission still going then is stopped, a finding
TARGETS = {"stepped": "executive.campaign.stepped_fleet", "process": "executive.campaign.fleet_process",
           "sitl": "executive.campaign.sitl_fleet"}
# A target's worlds all of one personality (ArduCopter SITL: --autopilot ardupilot-sitl).
ONLY = {"sitl": "ardupilot"}


def default_target() -> str:
    """The stepped target where it is installed, else the process one."""
    try:
        module = importlib.import_module(TARGETS["stepped"])
    except ImportError:
        return "process"
    return "stepped" if hasattr(module, "fly_fleet") else "process"


def target_function(name: str) -> Callable[[FleetWorld, Path, float], dict[str, Any]]:
    fly: Callable[[FleetWorld, Path, float], dict[str, Any]] = importlib.import_module(TARGETS[name]).fly_fleet
    return fly


@dataclass(frozen=True)
class FleetCampaign:
    """What every mission of a campaign shares: its fleet file, seed, fault spec, target and limits."""

    base: BaseFleet
    seed: int
    faults: str  # the --faults spec, as given
    target: str = "process"
    time_limit_s: float = TIME_LIMIT_S
    reallocation_limit_s: float = 5.0
    vehicles: int | None = None  # each mission's, instead of 2 to 8
    rates: tuple[tuple[FaultClass, float], ...] = ()
    fleet_rates: tuple[tuple[str, float], ...] = ()

    def replay(self, number: int) -> str:
        """The one command that flies this mission again (into a folder of its own)."""
        on = ["--autopilot", "ardupilot-sitl"] if self.target == "sitl" else ["--fleet-target", self.target]
        argv = ["bt-exec", "campaign", str(self.base.path), "--seed", str(self.seed), "--only", str(number),
                "--faults", self.faults, *on, "-o", f"again-{number}"]
        if self.vehicles is not None:
            argv[-2:-2] = ["--vehicles", str(self.vehicles)]
        return shlex.join(argv)


@dataclass(frozen=True)
class FleetMissionSpec:
    number: int
    world: FleetWorld
    classes: tuple[str, ...]

    def as_json(self) -> dict[str, Any]:
        return {"number": self.number, "seed": self.world.campaign_seed, "classes": list(self.classes),
                "vehicles": len(self.world.personalities),
                "personalities": self.world.personalities, "sim_faults": self.world.sim_faults,
                "fleet_faults": [vars(f) for f in self.world.fleet_faults]}


def draw_spec(campaign: FleetCampaign, number: int) -> FleetMissionSpec:
    world, classes = draw_mission(campaign.seed, number, campaign.base, dict(campaign.rates),
                                  dict(campaign.fleet_rates), campaign.vehicles, ONLY.get(campaign.target))
    if campaign.target == "sitl":  # the world as SITL flies it (its quad's pack), for the rules too
        from executive.campaign.sitl_fleet import for_sitl
        world = for_sitl(world)
    return FleetMissionSpec(number, world, tuple(classes))


def fly_mission(campaign: FleetCampaign, spec: FleetMissionSpec, folder: str | None, personality: str = "",
                target: Any = None) -> dict[str, Any]:
    """The engines' function (executive.campaign.engines): one mission into ``folder`` (None: a temporary
    folder, its files returned in the record's ``files``). ``personality`` and ``target`` are the flight
    campaign's; a fleet's are in its world and its campaign."""
    from executive.tree import quiet_ticks
    quiet_ticks.install()  # py_trees less its unread debug lines, as a flight campaign's workers: the same files
    if folder is not None:
        return fly(campaign, spec, Path(folder))
    with tempfile.TemporaryDirectory(prefix="bt-exec-fleet-mission-") as tmp:
        record = fly(campaign, spec, Path(tmp))
        record["files"] = {str(p.relative_to(tmp)): p.read_bytes() for p in sorted(Path(tmp).rglob("*"))
                           if p.is_file() and not p.name.endswith(".token")}
        return record


def fly(campaign: FleetCampaign, spec: FleetMissionSpec, folder: Path) -> dict[str, Any]:
    """Fly ``spec`` into ``folder`` (made empty first) and check it; the record ``result.json`` keeps."""
    from executive.campaign.fleet_invariants import FleetViolation, check_fleet
    from executive.campaign.fleet_logs import read_run_folder
    folder.mkdir(parents=True, exist_ok=True)
    for old in folder.iterdir():
        shutil.rmtree(old) if old.is_dir() else old.unlink()
    raised = None
    summary: dict[str, Any] = {}
    try:
        summary = target_function(campaign.target)(spec.world, folder, campaign.time_limit_s) or {}
    except Exception:  # the target raised: the mission's first violation, never the campaign's end
        raised = traceback.format_exc()
        (folder / "target-error.txt").write_text(raised)
    spec.world.write(folder)  # the world beside its run, whatever the target wrote
    check = check_fleet(read_run_folder(folder, spec.world), campaign.reallocation_limit_s)
    violations = [v.as_json() for v in check.violations]
    if raised is not None:
        violations.insert(0, FleetViolation("logs_whole", f"the target raised: {raised.strip().splitlines()[-1]}")
                          .as_json())
    elif not summary:
        violations.insert(0, FleetViolation("ends_on_ground", f"no fleet summary: the mission did not end within "
                                                              f"{campaign.time_limit_s:g} s").as_json())
    record = {"mission": spec.as_json(), "summary": _brief(summary), "violations": violations,
              "measures": check.measures, "command": campaign.replay(spec.number), "folder": str(folder)}
    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
    return record


def _brief(summary: dict[str, Any]) -> dict[str, Any]:
    """What the report reads of the fleet summary (summary.json keeps the whole)."""
    if not summary:
        return {}
    return {"exit_code": summary.get("exit_code"), "result": summary.get("result"),
            "pois_total": summary.get("pois_total"), "pois_flown": summary.get("pois_flown"),
            "makespan": summary.get("makespan"), "reallocations": len(summary.get("reallocations") or ()),
            "vehicles": {v["name"]: {"state": v.get("state"), "result": v.get("result"), "reason": v.get("reason")}
                         for v in summary.get("vehicles") or ()}}


def finished(folder: Path) -> dict[str, Any] | None:
    """The record of a mission already flown into ``folder``, or None."""
    try:
        record: dict[str, Any] = json.loads((folder / RESULT).read_text())
    except (OSError, ValueError):
        return None
    return record
