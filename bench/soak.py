"""Soak: survey flights back to back in one executive process, against a fresh simulator each (``--sim``).

Every flight must complete (exit 0) within ``FLIGHT_LIMIT_S``; one that does not is stopped with SIGTERM, and
its ``--log`` (kept in ``bench/soak-logs/``) holds the tree as it was (the runner logs it after a minute without
a change, and when stopped). After each, the process's threads, open file descriptors and resident
memory are read (``threading``, ``/proc/self/fd``, ``/proc/self/status``); none may grow from the 2nd flight
to the last (the 1st pays for imports and caches). The Python heap is traced from the 2nd flight on
(``tracemalloc``, after a collection): a leak of Python objects shows there at once, where RSS also moves with
the allocator's fragmentation.

    .venv/bin/python -m bench soak        # 30 flights at speed-up 200
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

from bench.common import Figure, save, table

ROOT = Path(__file__).resolve().parent.parent
FLIGHT_LIMIT_S = 120.0  # wall seconds: a survey at speed-up 200 takes about 3
SPEEDUP = 200.0


def _rss_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


def _fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def soak(flights: int = 30, speedup: float = SPEEDUP, logs: Path | None = None) -> list[dict[str, Any]]:
    """Fly the survey ``flights`` times in this process; one record per flight. A flight's log is kept in
    ``logs`` when it did not complete."""
    import gc
    import signal
    import tempfile
    import tracemalloc

    from executive.cli.main import main
    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in range(1, flights + 1):
            log = Path(tmp) / f"flight-{n}.jsonl"
            out = io.StringIO()
            t0 = time.monotonic()
            limit = threading.Timer(FLIGHT_LIMIT_S, os.kill, (os.getpid(), signal.SIGTERM))
            limit.start()
            try:
                with contextlib.redirect_stdout(out):
                    code = main(["run", str(ROOT / "missions" / "survey.yaml"), "--sim", "--speedup", str(speedup),
                                 "--json", "-qq", "--log", str(log)])
            finally:
                limit.cancel()
                limit.join()
            summary = json.loads(out.getvalue().strip().splitlines()[-1])
            if code != 0 and logs is not None:
                logs.mkdir(parents=True, exist_ok=True)
                (logs / log.name).write_text(log.read_text())
            log.unlink(missing_ok=True)
            records.append(_record(n, code, summary, t0))
            gc.collect()
            if tracemalloc.is_tracing():
                records[-1]["heap_kb"] = round(tracemalloc.get_traced_memory()[0] / 1024, 1)
            elif n == 1:
                tracemalloc.start()
    tracemalloc.stop()
    return records


def _record(n: int, code: int, summary: dict[str, Any], t0: float) -> dict[str, Any]:
    return {"flight": n, "code": code, "result": summary["result"], "reason": summary["reason"],
            "pois": f"{summary['pois_reached']}/{summary['pois_total']}",
            "wall_s": round(time.monotonic() - t0, 2), "threads": threading.active_count(),
            "fds": _fds(), "rss_mb": round(_rss_mb(), 1)}


def growth(records: list[dict[str, Any]]) -> dict[str, float]:
    """Threads, fds, RSS and the traced Python heap of the last flight less those of the 2nd."""
    second, last = records[min(1, len(records) - 1)], records[-1]
    return {k: round(last[k] - second[k], 1) for k in ("threads", "fds", "rss_mb", "heap_kb") if k in last}


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    flights = 2 if quick else 30
    records = soak(flights, logs=ROOT / "bench" / "soak-logs")
    grew = growth(records)
    failed = [r for r in records if r["code"] != 0]
    walls = sorted(r["wall_s"] for r in records)
    figure = Figure("soak", f"{flights} surveys, speed-up {SPEEDUP:g}", "bt-exec", [r["wall_s"] for r in records],
                    error=f"{len(failed)} flights failed: {failed[0]['reason']}" if failed else None,
                    extra={"flights": flights, "completed": flights - len(failed), "growth_2nd_to_last": grew,
                           "second": {k: records[min(1, flights - 1)][k] for k in ("threads", "fds", "rss_mb")},
                           "last": {k: records[-1][k] for k in ("threads", "fds", "rss_mb")}})
    save("soak", [figure])
    rows = [[f"{flights} surveys back to back, one process", f"{flights - len(failed)}/{flights} exit 0",
             f"{walls[len(walls) // 2]:.1f} s", f"{records[min(1, flights - 1)]['threads']} → {records[-1]['threads']}",
             f"{records[min(1, flights - 1)]['fds']} → {records[-1]['fds']}",
             f"{records[min(1, flights - 1)]['rss_mb']} → {records[-1]['rss_mb']} MB",
             f"{grew.get('heap_kb', 0):+g} kB"]]
    return table(f"Soak (simulator, speed-up {SPEEDUP:g}; 2nd flight → last)",
                 ["case", "completed", "median flight", "threads", "open fds", "RSS", "Python heap"], rows)


if __name__ == "__main__":
    print(run(quick="--quick" in sys.argv))
