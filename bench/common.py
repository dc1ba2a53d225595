"""What every benchmark shares: contenders alternated run by run, median/min/max, a table, its record.

Each run is a record appended to ``bench/results/NAME.json`` (committed): when, on what machine, at which commit,
under what load, quick or not, its figures and notes. ``python -m bench page`` writes docs/performance.md from
those records (bench/page.py)."""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

# The records' folder (BENCH_RESULTS names another: the tests' runs keep out of the committed records).
RESULTS = Path(os.environ.get("BENCH_RESULTS") or Path(__file__).resolve().parent / "results")
QUICK = False  # set by ``python -m bench --quick``: the records say their figures are tiny sizes, run once


@dataclass
class Figure:
    benchmark: str
    case: str  # e.g. "simulator, 100 items"
    contender: str
    seconds: list[float] = field(default_factory=list)
    error: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def median(self) -> float | None:
        return statistics.median(self.seconds) if self.seconds else None

    def row(self, unit: float = 1.0, suffix: str = " s", reference: Figure | None = None) -> list[str]:
        if self.error:
            return [self.case, self.contender, f"failed: {self.error}", "", "", ""]
        med, lo, hi = self.median, min(self.seconds), max(self.seconds)
        assert med is not None
        ratio = ""
        if reference is not None and reference.median:
            ratio = f"{med / reference.median:.2f}×"
        return [self.case, self.contender, f"{med * unit:.4g}{suffix}", f"{lo * unit:.4g}", f"{hi * unit:.4g}", ratio]


def alternate(contenders: dict[str, Callable[[], float]], runs: int, benchmark: str, case: str) -> list[Figure]:
    """Run each contender once per round, in turn, ``runs`` rounds; a contender that fails is reported, not hidden."""
    figures = {name: Figure(benchmark, case, name) for name in contenders}
    for _ in range(runs):
        for name, run in contenders.items():
            fig = figures[name]
            if fig.error:
                continue
            try:
                fig.seconds.append(run())
            except Exception as exc:  # a benchmark reports a contender that cannot run; it never hides it
                fig.error = f"{type(exc).__name__}: {exc}"[:160]
    return list(figures.values())


def table(title: str, header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = [title, "  " + "  ".join(h.ljust(w) for h, w in zip(header, widths))]
    lines += ["  " + "  ".join(str(c).ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(lines)


def save(name: str, figures: list[Figure], notes: list[str] | None = None) -> None:
    """Append this run of benchmark ``name`` to its record, ``RESULTS/NAME.json`` (every run kept, oldest first).
    A quick run (tiny sizes, once: a check that the benchmark runs) is recorded only where BENCH_RESULTS names
    the folder: the committed records, and so docs/performance.md, change only by a full run."""
    if QUICK and not os.environ.get("BENCH_RESULTS"):
        return
    RESULTS.mkdir(parents=True, exist_ok=True)
    path = RESULTS / f"{name}.json"
    records = load_records(path)
    records.append({"when": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": machine(),
                    "commit": commit(), "load": [round(x, 1) for x in os.getloadavg()], "quick": QUICK,
                    "figures": [dict(asdict(f), median=f.median) for f in figures], "notes": notes or []})
    path.write_text(json.dumps({"benchmark": name, "records": records}, indent=1, ensure_ascii=False) + "\n")


def load_records(path: Path) -> list[dict[str, Any]]:
    """The records in ``path`` (none if it does not exist yet)."""
    if not path.exists():
        return []
    records: list[dict[str, Any]] = json.loads(path.read_text())["records"]
    return records


def machine() -> str:
    return f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def commit() -> str | None:
    """The commit measured (``+changes`` when the work tree differs from it outside the records), or None."""
    root = Path(__file__).resolve().parent.parent
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True,
                              timeout=10)
        changed = subprocess.run(["git", "--no-optional-locks", "status", "--porcelain", "--untracked-files=no",
                                  "--", ".", ":(exclude)bench/results"], cwd=root, capture_output=True, text=True,
                                 timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    if head.returncode != 0:
        return None
    return head.stdout.strip() + ("+changes" if changed.stdout.strip() else "")


# Runs one command and prints its own rusage. The launcher is a bare interpreter: a child's peak RSS counts the
# pages it shares with its parent until exec, so children started from the benchmark (with the executive,
# MAVSDK and the simulator loaded) would all report at least the benchmark's own size.
_LAUNCHER = """
import json, os, subprocess, sys, time
t0 = time.perf_counter()
p = subprocess.Popen(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
out = p.stdout.read()
_, status, ru = os.wait4(p.pid, 0)
sys.stdout.write(json.dumps({"wall": time.perf_counter() - t0, "cpu": ru.ru_utime + ru.ru_stime,
                             "rss_mb": ru.ru_maxrss / 1024, "code": os.waitstatus_to_exitcode(status),
                             "out": out.decode("utf-8", "replace")}))
"""


@dataclass
class Usage:
    wall: float  # seconds
    cpu: float  # user + system seconds, with the children it waited for
    rss_mb: float  # peak resident set
    code: int
    out: str


def measured(argv: list[str], cwd: Path) -> Usage:
    """Run ``argv`` from a bare launcher and give its wall time, CPU, peak RSS, exit code and stdout.

    The child may write its bytecode cache, as an installed program does: a machine that sets
    PYTHONDONTWRITEBYTECODE would otherwise compile the executive's every module on every start."""
    import subprocess
    import sys
    # As installed: Python keeps the compiled bytecode of what it imports (__pycache__), unless told not to.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    proc = subprocess.run([sys.executable, "-S", "-c", _LAUNCHER, *argv], cwd=cwd, capture_output=True, text=True,
                          env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"the launcher failed: {proc.stderr[-300:]}")
    return Usage(**json.loads(proc.stdout))
