"""What the onboard API costs the flight: the survey at full telemetry (~450 messages/s) with ``--api`` and a
client on it (a WebSocket stream open, and the state read twice a second, as a camera manager or the live view
would), against the same flight without the API. Alternated run by run, each a fresh process and simulator.

Measured: the tick's own time (the summary's ``tick_ms``: p50, p99, max), and the executive's CPU seconds per
minute from its ``armed`` to its ``disarmed`` event (/proc/PID, the process alone). Goal: tick p99 within noise
(≤ 1.2× and ≤ +0.5 ms), CPU ≤ +5 % of a core.
"""

from __future__ import annotations

import asyncio
import json
import re
import statistics
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from bench.common import Figure, save, table
from bench.load import SIM_ARGS, armed_window

ROOT = Path(__file__).resolve().parent.parent
TOKEN = "bench-token-0123456789"


def _client(url: str, stop: threading.Event) -> None:
    """A stream open and the state read at 2 Hz until ``stop``."""
    import aiohttp

    async def run() -> None:
        async with aiohttp.ClientSession() as session:  # until stop, or the API goes with its flight
            async with session.ws_connect(f"{url}/api/v1/stream") as ws:
                while not stop.is_set():
                    try:
                        await ws.receive(timeout=0.25)
                    except asyncio.TimeoutError:
                        pass
                    async with session.get(f"{url}/api/v1/state") as r:
                        await r.read()
                    await asyncio.sleep(0.25)
    try:
        asyncio.run(run())
    except (aiohttp.ClientError, asyncio.TimeoutError, ConnectionError):
        pass


def _flight(speedup: float, api: bool) -> tuple[float, float, dict[str, float]]:
    """(window s, CPU s in it, tick_ms) of one survey."""
    from executive.sim.process import SimProcess
    folder = Path(tempfile.mkdtemp(prefix="bench-api-"))
    trace = folder / "trace.jsonl"
    extra: list[str] = []
    if api:
        (folder / "token").write_text(TOKEN)
        extra = ["--api", "127.0.0.1:0", "--api-token", str(folder / "token")]
    with SimProcess([*SIM_ARGS, "--speedup", str(speedup), "--trace", str(trace)]) as sim:
        proc = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", "missions/survey.yaml", "--connect",
                                 sim.url, "--json", *extra], cwd=ROOT, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        stop = threading.Event()
        lines: list[str] = []

        def read_err() -> None:
            assert proc.stderr is not None
            for line in proc.stderr:
                lines.append(line)
                m = re.search(r"onboard API on (http://\S+)", line)
                if m:
                    threading.Thread(target=_client, args=(m.group(1), stop), daemon=True).start()
        threading.Thread(target=read_err, daemon=True).start()
        try:
            window, cpu = armed_window(proc, trace)
            assert proc.stdout is not None
            out = proc.stdout.read()
            proc.wait(60)
        finally:
            stop.set()
            if proc.poll() is None:
                proc.kill()
    summary = json.loads(out.strip().splitlines()[-1])
    if summary["result"] != "completed":
        raise RuntimeError(f"the survey ended {summary['result']}: {summary['reason']}")
    if api and not any("onboard API on" in line for line in lines):
        raise RuntimeError("no onboard API came up")
    return window, cpu, summary["tick_ms"]


def run(quick: bool = False, runs: int = 3, peers: list[str] | None = None) -> str:
    runs = 1 if quick else min(runs, 3)
    speedup = 50.0 if quick else 10.0
    results: dict[bool, list[tuple[float, float, dict[str, float]]]] = {False: [], True: []}
    errors: list[str] = []
    for _ in range(runs):
        for api in (False, True):
            try:
                results[api].append(_flight(speedup, api))
            except Exception as exc:  # a benchmark reports what failed; it never hides it
                errors.append(f"{'with' if api else 'without'} the API: {type(exc).__name__}: {exc}"[:200])
    figures, rows = [], []
    for api, name in ((False, "no API"), (True, "--api, a stream open, the state read at 2 Hz")):
        flights = results[api]
        if not flights:
            figures.append(Figure("api", "survey, full telemetry", name, error="; ".join(errors) or "no run"))
            continue
        cpu = statistics.median(c / w * 60 for w, c, _ in flights)
        p50 = statistics.median(t["median"] for _, _, t in flights)
        p99 = statistics.median(t["p99"] for _, _, t in flights)
        worst = max(t["max"] for _, _, t in flights)
        figures.append(Figure("api", "survey, full telemetry", name, [w for w, _, _ in flights],
                              extra={"cpu_s_per_min": round(cpu, 2), "tick_p50_ms": p50, "tick_p99_ms": p99,
                                     "tick_max_ms": worst}))
        rows.append([name, f"{p50:.3f} ms", f"{p99:.3f} ms", f"{worst:.2f} ms", f"{cpu:.2f} s"])
    save("api", figures, errors)
    return table(f"The onboard API's cost in flight (~450 messages/s, speed-up {speedup:g}), median of {runs}",
                 ["executive", "tick p50", "tick p99", "tick max", "CPU per minute"], rows) + (
        "\n  " + "\n  ".join(errors) if errors else "")
