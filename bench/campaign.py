"""Campaign throughput: random-fault surveys on the stepped clock, flights a minute and CPU a flight, per engine.

The engines: the local pool with 1 and 2 workers, Ray started by the campaign on this machine (2 CPUs), and a
Ray cluster of a head and a second node started on this same machine (1 CPU each: the shape of a real cluster,
not more cores). CPU is the whole machine's (``/proc/stat``, every process: the driver, the workers, Ray's own),
so a quiet machine gives the truest figure.

    .venv/bin/python -m bench campaign          # 60 flights per engine, and 20 fleet missions of 3 vehicles

The fleet case: ``bt-exec campaign missions/fleet.yaml --vehicles 3 --fleet-target stepped`` on the local pool,
FLEET_MISSIONS of them, and what that rate makes of FLEET_GOAL (the goal: 500 three-vehicle missions in under 10
minutes on 2 cores; 500 take the best part of an hour to measure). It needs the stepped fleet target
(executive.campaign.stepped_fleet); without it the case is reported as failed, never flown on processes (minutes each).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.common import Figure, save, table

ROOT = Path(__file__).resolve().parent.parent
MISSION = ROOT / "missions" / "survey.yaml"
FLEET = ROOT / "missions" / "fleet.yaml"
FLEET_MISSIONS = 20
FLEET_GOAL = 500  # missions in under 10 minutes


def _cpu_s() -> float:
    """Seconds of CPU every process of the machine has used (user + nice + system), from /proc/stat."""
    fields = Path("/proc/stat").read_text().splitlines()[0].split()[1:]
    return (int(fields[0]) + int(fields[1]) + int(fields[2])) / os.sysconf("SC_CLK_TCK")


def _campaign(folder: Path, flights: int, args: list[str], mission: Path = MISSION) -> dict[str, Any]:
    cpu, wall = _cpu_s(), time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "campaign", str(mission), "--flights",
                           str(flights), "--seed", "1", "-o", str(folder), *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=3600)
    wall, cpu = time.monotonic() - wall, _cpu_s() - cpu
    report_path = folder / "campaign.json"
    if not report_path.exists():
        raise RuntimeError(f"exit {proc.returncode}: {proc.stderr.strip().splitlines()[-1:]}")
    report = json.loads(report_path.read_text())
    violations = report.get("flights_with_violations", report.get("missions_with_violations"))
    return {"wall_s": wall, "cpu_s_per_flight": cpu / flights, "flights_per_min": 60 * flights / wall,
            "violations": violations, "outcomes": report["by_outcome"]}


def _fleet_campaign(folder: Path, missions: int) -> dict[str, Any]:
    """Three-vehicle fleet missions on the stepped target, the local pool of 2."""
    from executive.campaign.fleet_campaign import default_target
    if default_target() != "stepped":
        raise RuntimeError("no stepped fleet target (executive.campaign.stepped_fleet.fly_fleet) installed")
    got = _campaign(folder, missions, ["--vehicles", "3", "--fleet-target", "stepped", "--workers", "2"], FLEET)
    got[f"wall_s_for_{FLEET_GOAL}"] = got["wall_s"] * FLEET_GOAL / missions  # at this rate
    return got


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _two_node_cluster(folder: Path, flights: int) -> dict[str, Any]:
    """A Ray head and a second node on this machine (1 CPU each), the campaign joining them by address."""
    ray = shutil.which("ray", path=str(Path(sys.executable).parent))
    if ray is None:
        raise RuntimeError("no ray command beside the interpreter (the campaign extra)")
    port = _free_port()
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    try:
        subprocess.run([ray, "start", "--head", f"--port={port}", "--num-cpus=1", "--include-dashboard=false",
                        "--disable-usage-stats"], check=True, capture_output=True, env=env, timeout=120)
        subprocess.run([ray, "start", f"--address=127.0.0.1:{port}", "--num-cpus=1"], check=True,
                       capture_output=True, env=env, timeout=120)
        return _campaign(folder, flights, ["--ray", f"127.0.0.1:{port}"])
    finally:
        subprocess.run([ray, "stop", "--force"], capture_output=True, env=env, timeout=120)


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    flights = 2 if quick else 60
    cases: list[tuple[str, Any]] = [("local pool, 2 workers", ["--workers", "2"])]
    if not quick:  # --quick keeps the campaign from rotting; the campaign's tests fly Ray
        cases.insert(0, ("local pool, 1 worker", ["--workers", "1"]))
        try:
            import ray  # noqa: F401
            cases += [("Ray on this machine, 2 CPUs", ["--ray", "--workers", "2"]),
                      ("Ray head + a second node, 1 CPU each", None)]
        except ImportError:
            pass
    figures = []
    rows = []
    fleet_missions = FLEET_MISSIONS
    if not quick:  # the fleet campaign's own tests fly a small one
        cases.append((f"fleet, {fleet_missions} missions of 3 vehicles, local pool, 2 workers (so {FLEET_GOAL})",
                      "fleet"))
    for name, args in cases:
        fig = Figure("campaign", f"{flights} random-fault surveys", name)
        with tempfile.TemporaryDirectory(prefix="bench-campaign-") as tmp:
            try:
                if args == "fleet":
                    got = _fleet_campaign(Path(tmp), fleet_missions)
                elif args is None:
                    got = _two_node_cluster(Path(tmp), flights)
                else:
                    got = _campaign(Path(tmp), flights, args)
                fig.seconds.append(got["wall_s"])
                fig.extra = {k: (round(v, 2) if isinstance(v, float) else v) for k, v in got.items()}
                wall = f"{got['wall_s']:.1f} s"
                if args == "fleet":
                    wall += f" ({FLEET_GOAL}: {got[f'wall_s_for_{FLEET_GOAL}'] / 60:.1f} min)"
                rows.append([name, f"{got['flights_per_min']:.1f}", f"{got['cpu_s_per_flight']:.2f} s", wall,
                             str(got["violations"])])
            except Exception as exc:  # a case that cannot run is reported, never hidden
                fig.error = f"{type(exc).__name__}: {exc}"[:200]
                rows.append([name, "failed", fig.error, "", ""])
        figures.append(fig)
    save("campaign", figures)
    return table(f"Campaigns of {flights} random-fault surveys (seed 1), and of fleet missions, the stepped clock",
                 ["engine", "flights (missions)/min", "CPU a flight", "wall", "with a violation"], rows)
