"""CPU and memory in flight: the survey flown against the simulator streaming ArduCopter's full telemetry.

The simulator runs with ``--full-telemetry`` (about 450 messages/s, what ArduCopter sends a ground station that
asks for every stream) at speed-up 10. Contenders, each a fresh process, alternated run by run:

* ``bt-exec``: ``bt-exec missions/survey.yaml --connect …``, start to disarmed at home;
* the floor: a bare pymavlink reader (``recv_match`` in a loop, nothing else) on the same stream for as long as
  the flight took.

Each gets its own simulator. Reported: CPU seconds (user + system, ``wait4``) per minute of wall time, and peak
RSS, against the floor's, and the flight's peak RSS against the import floor (``python -c "import py_trees,
pymavlink.dialects.v20.ardupilotmega, yaml"``). Goals: CPU within 1.5x the reader's, peak RSS within 1.2x the
import floor.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from bench.common import Figure, save, table

ROOT = Path(__file__).resolve().parent.parent
SIM_ARGS = ["--full-telemetry", "--gps-delay", "0", "--prearm", "0"]
IMPORT_FLOOR = [sys.executable, "-c", "import py_trees, pymavlink.dialects.v20.ardupilotmega, yaml"]
READER = """
import sys, time
from pymavlink import mavutil
conn = mavutil.mavlink_connection(sys.argv[1], source_system=254, dialect="ardupilotmega")
conn.mav.heartbeat_send(6, 8, 0, 0, 4)  # a UDP autopilot sends to whoever it has heard
end, n, beat = time.monotonic() + float(sys.argv[2]), 0, 0.0
while time.monotonic() < end:
    if time.monotonic() > beat:
        conn.mav.heartbeat_send(6, 8, 0, 0, 4)
        beat = time.monotonic() + 1.0
    if conn.recv_match(blocking=True, timeout=0.1) is not None:
        n += 1
print(n)
"""


def _measured(argv: list[str]) -> tuple[float, float, float, str]:
    """(wall s, CPU s, peak RSS MB, stdout) of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdout is not None
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) not in (0, 1):
        raise RuntimeError(f"{' '.join(argv[1:3])} exited {os.waitstatus_to_exitcode(status)}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, out


def _flight(speedup: float) -> tuple[float, float, float]:
    from executive.sim.process import SimProcess
    with SimProcess([*SIM_ARGS, "--speedup", str(speedup)]) as sim:
        wall, cpu, rss, out = _measured([sys.executable, "-m", "executive.cli", "run", "missions/survey.yaml",
                                         "--connect", sim.url, "--json", "-q"])
    summary = json.loads(out.strip().splitlines()[-1])
    if summary["result"] != "completed":
        raise RuntimeError(f"the survey ended {summary['result']}: {summary['reason']}")
    return wall, cpu, rss


def _reader(seconds: float) -> tuple[float, float, float, int]:
    from executive.sim.process import SimProcess
    with SimProcess([*SIM_ARGS, "--speedup", "10"]) as sim:
        time.sleep(0.5)  # the streams are under way, as they are when the executive finds the autopilot
        wall, cpu, rss, out = _measured([sys.executable, "-c", READER, sim.url, str(seconds)])
    return wall, cpu, rss, int(out.strip() or 0)


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    runs = 1 if quick else min(runs, 3)
    speedup = 50.0 if quick else 10.0
    flights: list[tuple[float, float, float]] = []
    readers: list[tuple[float, float, float, int]] = []
    imports: list[float] = []
    errors: list[str] = []
    for _ in range(runs):
        try:
            flights.append(_flight(speedup))
            readers.append(_reader(flights[-1][0]))
            imports.append(_measured(IMPORT_FLOOR)[2])
        except Exception as exc:  # a benchmark reports what failed; it never hides it
            errors.append(f"{type(exc).__name__}: {exc}"[:160])
            break
    if not flights or not readers:
        save("load", [Figure("load", "survey, full telemetry", "bt-exec", error="; ".join(errors))])
        return f"load: failed: {'; '.join(errors)}"

    def per_min(rows: list[Any]) -> float:
        return statistics.median(cpu / wall * 60 for wall, cpu, *_ in rows)

    exec_cpu, floor_cpu = per_min(flights), per_min(readers)
    exec_rss, floor_rss = statistics.median(f[2] for f in flights), statistics.median(r[2] for r in readers)
    import_rss = statistics.median(imports)
    rate = statistics.median(r[3] / r[0] for r in readers)
    figures = [
        Figure("load", "survey, full telemetry", "bt-exec", [f[0] for f in flights],
               extra={"cpu_s_per_min": round(exec_cpu, 2), "peak_rss_mb": round(exec_rss, 1)}),
        Figure("load", "survey, full telemetry", "bare pymavlink reader", [r[0] for r in readers],
               extra={"cpu_s_per_min": round(floor_cpu, 2), "peak_rss_mb": round(floor_rss, 1),
                      "messages_per_s": round(rate)}),
        Figure("load", "import floor", "python -c import …", [], extra={"peak_rss_mb": round(import_rss, 1)}),
    ]
    save("load", figures, errors)
    rows = [["bt-exec, the survey", f"{exec_cpu:.2f} s", f"{exec_cpu / floor_cpu:.2f}×", f"{exec_rss:.1f} MB",
             f"{exec_rss / import_rss:.2f}×"],
            [f"bare pymavlink reader ({rate:.0f} msg/s)", f"{floor_cpu:.2f} s", "1.00×", f"{floor_rss:.1f} MB",
             f"{floor_rss / import_rss:.2f}×"],
            ["import floor", "", "", f"{import_rss:.1f} MB", "1.00×"]]
    return table(f"In flight at ~450 messages/s, speed-up {speedup:g}, median of {len(flights)}",
                 ["process", "CPU per minute", "÷ reader", "peak RSS", "÷ import floor"], rows) + (
        "\n  " + "\n  ".join(errors) if errors else "")
