"""Start-up: ``bt-exec check missions/survey.yaml`` and ``bt-exec --help`` against the import floor.

The floor is ``python -c "import py_trees, pymavlink.dialects.v20.ardupilotmega, yaml"``: what any executive built
on these parts must load. Each run is a fresh process; wall time, and its peak RSS (``wait4``'s rusage of that
child), and its CPU time (user + system, from the same rusage: less moved by others' load on a shared machine
than wall time), alternated run by run. Goal: within 1.3x of the floor.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

from bench.common import alternate, measured, save, table

ROOT = Path(__file__).resolve().parent.parent
COMMANDS = {
    "import floor": [sys.executable, "-c", "import py_trees, pymavlink.dialects.v20.ardupilotmega, yaml"],
    "bt-exec check missions/survey.yaml": [sys.executable, "-m", "executive.cli", "check", "missions/survey.yaml"],
    "bt-exec --help": [sys.executable, "-m", "executive.cli", "--help"],
}


def _timed(argv: list[str], rss: list[float], cpu: list[float]) -> float:
    usage = measured(argv, ROOT)
    if usage.code != 0:
        raise RuntimeError(f"{' '.join(argv[1:])} exited {usage.code}")
    rss.append(usage.rss_mb)
    cpu.append(usage.cpu)
    return usage.wall


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    rss: dict[str, list[float]] = {name: [] for name in COMMANDS}
    cpu: dict[str, list[float]] = {name: [] for name in COMMANDS}
    runs = max(runs, 1)
    figures = alternate({name: (lambda a=argv, r=rss[name], c=cpu[name]: _timed(a, r, c))
                         for name, argv in COMMANDS.items()}, runs, "startup", "wall time")
    floor = figures[0]
    rows = []
    for f in figures:
        mb = statistics.median(rss[f.contender]) if rss[f.contender] else None
        cpu_s = statistics.median(cpu[f.contender]) if cpu[f.contender] else None
        f.extra["peak_rss_mb"], f.extra["cpu_s"] = mb, cpu_s
        row = f.row(1.0, " s", floor)
        floor_mb, floor_cpu = floor.extra.get("peak_rss_mb"), floor.extra.get("cpu_s")
        row += [f"{cpu_s:.3f} s", f"{cpu_s / floor_cpu:.2f}×" if floor_cpu else ""] if cpu_s else ["", ""]
        rows.append(row + ([f"{mb:.1f} MB", f"{mb / floor_mb:.2f}×" if floor_mb else ""] if mb else ["", ""]))
    save("startup", figures)
    return table(f"Start-up, median of {runs} alternated runs", ["case", "command", "wall", "min", "max",
                                                                 "÷ floor", "CPU", "÷ floor", "peak RSS", "÷ floor"],
                 rows)
