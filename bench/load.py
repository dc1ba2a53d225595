"""CPU and memory in flight: the survey flown against the simulator streaming ArduCopter's full telemetry.

The simulator runs with ``--full-telemetry`` (about 450 messages/s, what ArduCopter sends a ground station that
asks for every stream) at speed-up 10. Contenders, each a fresh process with its own simulator, alternated run
by run:

* ``bt-exec``: ``bt-exec missions/survey.yaml --connect …``, measured from the simulator's ``armed`` event to its
  ``disarmed`` event (its trace), so start-up and pre-flight (the imports, route planning in its worker
  process) are not counted as flight;
* the floor: a bare pymavlink reader (``recv_match`` in a loop, nothing else) on the same stream, measured over
  a window as long, once its stream flows.

Both are read from ``/proc/PID``: CPU seconds (user + system of that process alone) per minute of the window,
and the process's own peak RSS (VmHWM). The import floor is ``python -c "import py_trees,
pymavlink.dialects.v20.ardupilotmega, yaml"``'s peak RSS. Goals: CPU within 1.5x the reader's, peak RSS within
1.2x the import floor.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.common import Figure, measured, save, table

ROOT = Path(__file__).resolve().parent.parent
SIM_ARGS = ["--full-telemetry", "--gps-delay", "0", "--prearm", "0"]
IMPORT_FLOOR = [sys.executable, "-c", "import py_trees, pymavlink.dialects.v20.ardupilotmega, yaml"]
READER = """
import sys, time
from executive.mavlink.mavutil_v2 import mavutil
conn = mavutil.mavlink_connection(sys.argv[1], source_system=254, dialect="ardupilotmega")
end, n, beat = time.monotonic() + float(sys.argv[2]), 0, 0.0
while time.monotonic() < end:
    if time.monotonic() > beat:  # a UDP autopilot sends to whoever it has heard
        conn.mav.heartbeat_send(6, 8, 0, 0, 4)
        beat = time.monotonic() + 1.0
    if conn.recv_match(blocking=True, timeout=0.1) is not None:
        n += 1
print(n)
"""
TICK = os.sysconf("SC_CLK_TCK")


def cpu_s(pid: int) -> float:
    """User + system seconds of one process (not its children), from /proc/PID/stat."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmHWM")


def _events(trace: Path, seen: int) -> tuple[list[str], int]:
    if not trace.exists():
        return [], seen
    lines = trace.read_text().splitlines()
    out = [json.loads(line).get("event", "") for line in lines[seen:] if '"event"' in line]
    return out, len(lines)


def armed_window(proc: subprocess.Popen, trace: Path, timeout_s: float = 300) -> tuple[float, float]:
    """(seconds, CPU seconds of ``proc``) from the simulator's ``armed`` event to its ``disarmed`` (its trace)."""
    armed_at = cpu0 = None
    seen, end = 0, time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        events, seen = _events(trace, seen)
        if armed_at is None and "armed" in events:
            armed_at, cpu0 = time.monotonic(), cpu_s(proc.pid)
        if armed_at is not None and "disarmed" in events:
            return time.monotonic() - armed_at, cpu_s(proc.pid) - (cpu0 or 0.0)
        time.sleep(0.05)
    raise RuntimeError("the flight did not arm and disarm")


def _flight(speedup: float) -> tuple[float, float, float]:
    """(window s, CPU s in the window, peak RSS MB) of bt-exec flying the survey."""
    from executive.sim.process import SimProcess
    trace = Path(tempfile.mkdtemp(prefix="bench-load-")) / "trace.jsonl"
    with SimProcess([*SIM_ARGS, "--speedup", str(speedup), "--trace", str(trace)]) as sim:
        proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", "missions/survey.yaml", "--connect",
                                 sim.url, "--json", "-q"], cwd=ROOT, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True)
        try:
            window, cpu = armed_window(proc, trace)
            rss = peak_rss_mb(proc.pid)
            out, _ = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
    summary = json.loads(out.strip().splitlines()[-1])
    if summary["result"] != "completed":
        raise RuntimeError(f"the survey ended {summary['result']}: {summary['reason']}")
    return window, cpu, rss


def _reader(seconds: float) -> tuple[float, float, float, int]:
    """(window s, CPU s in the window, peak RSS MB, messages) of the bare reader."""
    from executive.sim.process import SimProcess
    with SimProcess([*SIM_ARGS, "--speedup", "10"]) as sim:
        proc = subprocess.Popen([sys.executable, "-c", READER, sim.url, str(seconds + 3.0)], cwd=ROOT,
                                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            time.sleep(2.0)  # connected, the stream flowing
            t0, cpu0 = time.monotonic(), cpu_s(proc.pid)
            time.sleep(seconds)
            window, cpu, rss = time.monotonic() - t0, cpu_s(proc.pid) - cpu0, peak_rss_mb(proc.pid)
            out, _ = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
    return window, cpu, rss, int(out.strip() or 0)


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
            imports.append(measured(IMPORT_FLOOR, ROOT).rss_mb)
        except Exception as exc:  # a benchmark reports what failed; it never hides it
            errors.append(f"{type(exc).__name__}: {exc}"[:160])
            break
    if not flights or not readers:
        save("load", [Figure("load", "survey, full telemetry", "bt-exec", error="; ".join(errors))])
        return f"load: failed: {'; '.join(errors)}"
    exec_cpu = statistics.median(cpu / window * 60 for window, cpu, _ in flights)
    floor_cpu = statistics.median(cpu / window * 60 for window, cpu, _, _ in readers)
    exec_rss, floor_rss = statistics.median(f[2] for f in flights), statistics.median(r[2] for r in readers)
    import_rss = statistics.median(imports)
    rate = statistics.median(r[3] / (r[0] + 3.0) for r in readers)
    figures = [
        Figure("load", "survey, full telemetry", "bt-exec", [f[0] for f in flights],
               extra={"cpu_s_per_min": round(exec_cpu, 2), "peak_rss_mb": round(exec_rss, 1)}),
        Figure("load", "survey, full telemetry", "bare pymavlink reader", [r[0] for r in readers],
               extra={"cpu_s_per_min": round(floor_cpu, 2), "peak_rss_mb": round(floor_rss, 1),
                      "messages_per_s": round(rate)}),
        Figure("load", "import floor", "python -c import …", [], extra={"peak_rss_mb": round(import_rss, 1)}),
    ]
    save("load", figures, errors)
    rows = [["bt-exec, the survey (armed to disarmed)", f"{exec_cpu:.2f} s", f"{exec_cpu / floor_cpu:.2f}×",
             f"{exec_rss:.1f} MB", f"{exec_rss / import_rss:.2f}×"],
            [f"bare pymavlink reader ({rate:.0f} msg/s)", f"{floor_cpu:.2f} s", "1.00×", f"{floor_rss:.1f} MB",
             f"{floor_rss / import_rss:.2f}×"],
            ["import floor", "", "", f"{import_rss:.1f} MB", "1.00×"]]
    return table(f"In flight at ~450 messages/s, speed-up {speedup:g}, median of {len(flights)}",
                 ["process", "CPU per minute", "÷ reader", "peak RSS", "÷ import floor"], rows) + (
        "\n  " + "\n  ".join(errors) if errors else "")
