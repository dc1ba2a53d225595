"""Wall time of the flagship survey (~1 km) against the built-in simulator at speed-up 20; goal under 15 s.

    .venv/bin/python -m bench survey
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from bench.common import alternate, save

ROOT = Path(__file__).resolve().parent.parent


def _once(speedup: int) -> float:
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                          "--sim", "--speedup", str(speedup), "--json", "-q"], capture_output=True, text=True,
                         cwd=ROOT, timeout=300)
    elapsed = time.perf_counter() - t0
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    if summary["result"] != "completed":
        raise RuntimeError(f"the survey ended {summary['result']}: {summary['reason']}")
    return elapsed


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    speedup = 50 if quick else 20
    runs = 1 if quick else min(runs, 3)
    figures = alternate({"survey": lambda: _once(speedup)}, runs, "survey", f"speed-up {speedup}")
    save("survey", figures)
    f = figures[0]
    if f.error:
        return f"survey: failed: {f.error}"
    return (f"The survey at speed-up {speedup}, start to disarmed at home: median {f.median:.1f} s wall over "
            f"{runs} runs (min {min(f.seconds):.1f}, max {max(f.seconds):.1f})")
