"""The process target of a fleet campaign: a world flown by ``bt-exec fleet FLEET.yaml --sim --out DIR`` as a
subprocess, each vehicle its own ``bt-exec run --sim`` process, on the machine's clock at ``--speedup``.

No repeatability (wall time, processes); it flies the real coordinator and executives, so the fleet's rules can be
checked on real run folders. The stepped target (executive.campaign.stepped_fleet) is the fleet campaign's default
where it is installed. The fleet's faults are caused from here, from the release (``coordinator.jsonl``'s ``release``):

- ``executive_killed``: SIGKILL to the vehicle's executive (its simulator, in the executive's session, flies on);
- ``api_silent``: SIGSTOP, then SIGCONT: the whole executive stops for the time, not only its API (the simulated
  autopilot flies its mission on in AUTO meanwhile);
- ``coordinator_restart``: SIGKILL to the coordinator, and ``bt-exec fleet --attach DIR`` after the time.

The run folder gains ``fleet.yaml`` and ``world.json`` (the world), ``coordinator.out.json`` and
``coordinator.err.log`` (the coordinator's stdout and stderr; ``coordinator-2.*`` for the one attached after a
restart) and ``faults.jsonl`` (each fleet fault caused, and when).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from executive.campaign.fleet_world import FleetFault, FleetWorld

SPEEDUP = 10.0
START_S = 120.0  # wall seconds for the executives to start and find their simulators, beyond the flight


def fly_fleet(world: FleetWorld, folder: Path, limit_s: float, speedup: float = SPEEDUP) -> dict[str, Any]:
    """Fly ``world`` into ``folder``; the fleet summary (``summary.json``), or ``{}`` when none was written."""
    fleet_file = world.write(folder)
    faults = [f"--sim-fault={world.index_of(name)}:{_wall(f, speedup)}" for name, fs in world.sim_faults.items()
              for f in fs]
    common = ["--json", "--ready-timeout", str(START_S)]  # an attached coordinator takes the speed-up of the folder
    first = _coordinator(folder, [str(fleet_file), "--sim", "--out", str(folder), "--speedup", f"{speedup:g}",
                                  *common, *faults], "coordinator")
    processes = [first]
    end = time.monotonic() + START_S + limit_s / speedup
    todo = sorted(world.fleet_faults, key=lambda f: f.at_s)
    resume: list[tuple[float, Any]] = []
    released: float | None = None
    with open(folder / "faults.jsonl", "a") as said:
        while time.monotonic() < end:
            current = processes[-1]
            if released is None:
                released = _released(folder)
            # A restart comes after the release: a fleet never released (not flown, cancelled) has none to wait for.
            restart = released is not None and any(f.kind == "coordinator_restart" for f in todo)
            if current.poll() is not None and not restart and not any(kind == "attach" for _, kind in resume):
                break
            now = time.time()
            if released is not None:
                while todo and now >= released + todo[0].at_s / speedup:
                    fault = todo.pop(0)
                    resume += _cause(fault, folder, current, speedup, said)
                for item in [r for r in resume if now >= r[0]]:
                    resume.remove(item)
                    if item[1] == "attach":
                        processes.append(_coordinator(folder, [str(fleet_file), "--attach", str(folder), *common],
                                                      f"coordinator-{len(processes) + 1}"))
                        said.write(json.dumps({"time": round(time.time(), 3), "kind": "attach"}) + "\n")
                    else:
                        _signal(item[1], signal.SIGCONT)
            time.sleep(0.05)
    for p in processes:
        if p.poll() is None:
            p.kill()
            p.wait()
    _reap(folder)
    try:
        summary: dict[str, Any] = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        return {}
    return summary


def _wall(fault: str, speedup: float) -> str:
    """The simulator's outage and reboot last wall-clock seconds (bt-exec sim --help): a world's are simulated."""
    kind, _, rest = fault.partition(":")
    if kind not in ("outage", "reboot"):
        return fault
    seconds, _, at = rest.partition("@")
    return f"{kind}:{float(seconds) / speedup:.2f}@{at}"


def _coordinator(folder: Path, args: list[str], name: str) -> subprocess.Popen[bytes]:
    with open(folder / f"{name}.out.json", "w") as out, open(folder / f"{name}.err.log", "w") as err:
        return subprocess.Popen([sys.executable, "-m", "executive.cli.fleet_world_homes", *args],
                                stdin=subprocess.DEVNULL, stdout=out, stderr=err, start_new_session=True)


def _released(folder: Path) -> float | None:
    try:
        lines = (folder / "coordinator.jsonl").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        try:
            event = json.loads(line)
        except ValueError:
            continue
        if event.get("kind") == "release":
            return float(event["time"])
    return None


def _pid(folder: Path, vehicle: str | None) -> int | None:
    try:
        record = json.loads((folder / "executives.json").read_text())
    except (OSError, ValueError):
        return None
    return next((e.get("pid") for e in record.get("executives", ()) if e.get("name") == vehicle), None)


def _signal(pid: int | None, sig: int) -> None:
    if pid is None:
        return
    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        pass


def _cause(fault: FleetFault, folder: Path, coordinator: subprocess.Popen[bytes], speedup: float,
           said: Any) -> list[tuple[float, Any]]:
    """Cause ``fault`` now; what to do later: (time.time(), pid to SIGCONT | "attach")."""
    said.write(json.dumps({"time": round(time.time(), 3), **vars(fault)}) + "\n")
    said.flush()
    if fault.kind == "coordinator_restart":
        coordinator.kill()
        coordinator.wait()
        return [(time.time() + fault.duration_s / speedup, "attach")]
    pid = _pid(folder, fault.vehicle)
    if fault.kind == "executive_killed":
        _signal(pid, signal.SIGKILL)
        return []
    _signal(pid, signal.SIGSTOP)
    return [(time.time() + fault.duration_s / speedup, pid)]


def _reap(folder: Path) -> None:
    """Every executive's session ended (a killed executive's simulator flies on in it otherwise)."""
    try:
        record = json.loads((folder / "executives.json").read_text())
    except (OSError, ValueError):
        return
    for e in record.get("executives", ()):
        pid = e.get("pid")
        if pid:
            try:
                os.killpg(pid, signal.SIGCONT)
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
