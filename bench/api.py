"""What the onboard API costs the flight: the survey at full telemetry (~450 messages/s) with ``--api`` and a
client on it (a WebSocket stream open, and the state read twice a second, as a camera manager would), and with
three live-view viewers on it (each loads the page, its script and style, the view and the track, and keeps the
stream open, as the page in a browser does), against the same flight without the API. Alternated run by run,
each a fresh process and simulator.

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
        # Until stop, or the API goes with its flight.
        async with aiohttp.ClientSession() as session, session.ws_connect(f"{url}/api/v1/stream") as ws:
            while not stop.is_set():
                try:
                    await ws.receive(timeout=0.25)
                except TimeoutError:
                    pass
                async with session.get(f"{url}/api/v1/state") as r:
                    await r.read()
                await asyncio.sleep(0.25)
    try:
        asyncio.run(run())
    except (TimeoutError, aiohttp.ClientError, ConnectionError):
        pass


def _viewer(url: str, stop: threading.Event, received: list[int]) -> None:
    """What the live view's page asks of the API (executive/api/page/view.js), then its stream until ``stop``."""
    import aiohttp

    async def run() -> None:
        headers = {"Authorization": f"Bearer {TOKEN}", "Accept-Encoding": "gzip"}
        async with aiohttp.ClientSession(headers=headers) as session:
            for path in ("/", "/view/view.js", "/view/view.css", "/api/v1/view", "/api/v1/track"):
                async with session.get(url + path) as r:
                    received[0] += len(await r.read())
            async with session.ws_connect(f"{url}/api/v1/stream?token={TOKEN}") as ws:
                while not stop.is_set():
                    try:
                        msg = await ws.receive(timeout=0.25)
                    except TimeoutError:
                        continue
                    if msg.type != aiohttp.WSMsgType.TEXT:
                        break
                    received[0] += len(msg.data)
    try:
        asyncio.run(run())
    except (TimeoutError, aiohttp.ClientError, ConnectionError):
        pass


VIEWERS = 3
MODES = (("none", "no API"), ("client", "--api, a stream open, the state read at 2 Hz"),
         ("viewers", f"--api, {VIEWERS} live-view viewers"))


def _flight(speedup: float, mode: str) -> tuple[float, float, dict[str, float], float]:
    """(window s, CPU s in it, tick_ms, bytes sent to each viewer per second) of one survey."""
    from executive.sim.process import SimProcess
    folder = Path(tempfile.mkdtemp(prefix="bench-api-"))
    trace = folder / "trace.jsonl"
    extra: list[str] = []
    api = mode != "none"
    received = [0]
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
                if m and mode == "client":
                    threading.Thread(target=_client, args=(m.group(1), stop), daemon=True).start()
                elif m:
                    for _ in range(VIEWERS):
                        threading.Thread(target=_viewer, args=(m.group(1), stop, received), daemon=True).start()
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
    seconds = float(summary.get("duration_s") or window or 1.0)
    return window, cpu, summary["tick_ms"], received[0] / VIEWERS / seconds


def run(quick: bool = False, runs: int = 3, peers: list[str] | None = None) -> str:
    runs = 1 if quick else min(runs, 3)
    speedup = 50.0 if quick else 10.0
    results: dict[str, list[tuple[float, float, dict[str, float], float]]] = {m: [] for m, _ in MODES}
    errors: list[str] = []
    modes = [(m, n) for m, n in MODES if not quick or m == "viewers"]  # --quick: that it runs, not a comparison
    for _ in range(runs):
        for mode, name in modes:
            try:
                results[mode].append(_flight(speedup, mode))
            except Exception as exc:  # a benchmark reports what failed; it never hides it
                errors.append(f"{name}: {type(exc).__name__}: {exc}"[:200])
    figures, rows = [], []
    for mode, name in modes:
        flights = results[mode]
        if not flights:
            figures.append(Figure("api", "survey, full telemetry", name, error="; ".join(errors) or "no run"))
            continue
        cpu = statistics.median(c / w * 60 for w, c, _, _ in flights)
        p50 = statistics.median(t["median"] for _, _, t, _ in flights)
        p99 = statistics.median(t["p99"] for _, _, t, _ in flights)
        worst = max(t["max"] for _, _, t, _ in flights)
        extra = {"cpu_s_per_min": round(cpu, 2), "tick_p50_ms": p50, "tick_p99_ms": p99, "tick_max_ms": worst}
        if mode == "viewers":
            extra["viewer_bytes_per_s"] = round(statistics.median(b for _, _, _, b in flights))
        figures.append(Figure("api", "survey, full telemetry", name, [w for w, _, _, _ in flights], extra=extra))
        rows.append([name, f"{p50:.3f} ms", f"{p99:.3f} ms", f"{worst:.2f} ms", f"{cpu:.2f} s",
                     f"{extra['viewer_bytes_per_s'] / 1000:.1f} kB/s" if "viewer_bytes_per_s" in extra else "-"])
    save("api", figures, errors)
    return table(f"The onboard API's cost in flight (~450 messages/s, speed-up {speedup:g}), median of {runs}",
                 ["executive", "tick p50", "tick p99", "tick max", "CPU per minute", "to each viewer"], rows) + (
        "\n  " + "\n  ".join(errors) if errors else "")
