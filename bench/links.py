"""Lossy and broken links: uploads under loss, an outage in an upload and in a flight, against the simulator.

Not a speed race: each trial is judged. An upload trial runs ``bt-exec upload FILE --json`` (its defaults: read
back and compared) on 100 items against the simulator in this process with ``loss:P`` both ways, a fresh seed
per trial. Its outcome is checked against what the simulator holds afterwards (its own store, not a download
over the lossy link), compared with what the same file leaves on a clean link:

- ``ok``: exit 0 and the store is the clean one.
- ``failed cleanly``: exit 1 with a reason (the store may be partial: ArduPilot keeps items as they come).
- ``wrong``: exit 0 with any other store, or a failure without a reason. There must never be one.

Outages silence the simulator both ways: in an upload once it has item 50 (1 s, then 4 s: more than the
retries cover), and in a flight of the survey (``outage:8@T``, wall seconds, from shortly after take-off), which
must resynchronise and complete with one arm and one upload.

    .venv/bin/python -m bench links      # 20 trials at each loss rate, 5 of each outage
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.common import save, table

ROOT = Path(__file__).resolve().parent.parent
HOME = (-30.0720, -51.1200)
LOSS_RATES = (0.1, 0.2, 0.3)


def write_mission(path: Path, n: int) -> Path:
    """A QGC WPL of ``n`` items: home, a take-off, waypoints on a 10 x N grid near home, some with a hold."""
    rows = [(0, 16, 0, 0, *HOME, 10.0), (3, 22, 0, 0, *HOME, 20.0)]
    for i in range(n - 2):
        lat, lon = HOME[0] + 0.0002 * (i // 10), HOME[1] + 0.0002 * (i % 10)
        rows.append((3, 16, float(i % 3), 0, lat, lon, 20.0 + i % 7))
    path.write_text("QGC WPL 110\n" + "".join(
        f"{seq}\t{int(seq == 0)}\t{frame}\t{cmd}\t{p1}\t{p2}\t0\t0\t{lat:.7f}\t{lon:.7f}\t{alt}\t1\n"
        for seq, (frame, cmd, p1, p2, lat, lon, alt) in enumerate(rows)))
    return path


def _sim(faults: list[str], seed: int, speedup: float = 1.0, trace: Path | None = None) -> Any:
    from executive.sim.autopilot import SimAutopilot
    from executive.sim.faults import parse_fault
    from executive.sim.transport import UdpTransport
    from executive.sim.vehicle_model import Config
    config = Config(gps_delay_s=0.0, prearm_s=0.0, boot_s=0.0)
    return SimAutopilot(UdpTransport("127.0.0.1", 0, seed=seed), config, speedup,
                        [parse_fault(f) for f in faults], 700, trace).start()


def stored(sim: Any) -> list[tuple[Any, ...]]:
    """The simulator's mission store without home (seq 0 is ArduPilot's home, rewritten on arming)."""
    return [(i.frame, i.command, i.param1, i.param2, i.param3, i.param4, i.x, i.y, i.z, i.autocontinue)
            for i in sim.model.mission[1:]]


def _bt_exec(*argv: str, timeout: float = 180) -> tuple[int, dict[str, Any], str]:
    proc = subprocess.run([sys.executable, "-m", "executive.cli", *argv], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout)
    lines = proc.stdout.strip().splitlines()
    return proc.returncode, (json.loads(lines[-1]) if lines else {}), proc.stderr


def reference(mission: Path) -> list[tuple[Any, ...]]:
    """What the file leaves in the simulator over a clean link."""
    sim = _sim([], seed=0)
    try:
        code, out, err = _bt_exec("upload", str(mission), "--connect", _url(sim), "--json")
        if code != 0:
            raise RuntimeError(f"the clean upload failed: {out} {err[-500:]}")
        return stored(sim)
    finally:
        sim.stop()


def _url(sim: Any) -> str:
    return f"udpout:127.0.0.1:{sim.transport.address[1]}"


def _silence_at_item(sim: Any, seq: int, seconds: float) -> None:
    """Silence the link both ways for ``seconds`` once the simulator has item ``seq`` of an upload."""
    server = sim.server
    on_item = server._on_item
    done = []

    def wrapped(msg: Any, *args: Any) -> None:
        on_item(msg, *args)
        if msg.seq == seq and not done:
            done.append(seq)
            sim.transport.silent_until = time.monotonic() + seconds

    server._on_item = wrapped


LOSSY_RADIO = ("--retries", "20")  # what README advises on a lossy radio


def upload_trial(mission: Path, clean: list[tuple[Any, ...]], loss: float = 0.0, seed: int = 1,
                 outage: tuple[int, float] | None = None, options: tuple[str, ...] = ()) -> dict[str, Any]:
    """One judged upload: ``verdict`` is ``ok``, ``failed cleanly`` or ``wrong`` (see the module docstring)."""
    sim = _sim([f"loss:{loss}"] if loss else [], seed)
    if outage:
        _silence_at_item(sim, *outage)
    try:
        t0 = time.monotonic()
        code, out, err = _bt_exec("upload", str(mission), "--connect", _url(sim), "--json", *options)
        wall = time.monotonic() - t0
    finally:
        sim.stop()
    held = stored(sim)
    reason = out.get("verify_error") or out.get("detail") or (out.get("result") if code else None)
    if code == 0:
        verdict = "ok" if held == clean else "wrong"
    else:
        verdict = "failed cleanly" if code == 1 and reason else "wrong"
    return {"verdict": verdict, "code": code, "result": out.get("result"), "reason": reason,
            "seconds": out.get("seconds"), "verify_s": out.get("verify_s"), "wall_s": round(wall, 3),
            "stored": len(held), "note": out.get("note"), "stderr": err[-300:] if verdict == "wrong" else ""}


def flight_trial(fault: str, speedup: float = 20.0) -> dict[str, Any]:
    """The flagship survey with ``fault``; judged by the simulator's trace."""
    with tempfile.TemporaryDirectory() as tmp:
        trace = Path(tmp) / "trace.jsonl"
        sim = _sim([fault], seed=1, speedup=speedup, trace=trace)
        try:
            code, out, _err = _bt_exec("run", str(ROOT / "missions" / "survey.yaml"), "--connect", _url(sim),
                                      "--json", timeout=300)
        finally:
            sim.stop()
        with open(trace) as lines:
            records = [json.loads(line) for line in lines]
    arrived = [r for r in records if r.get("dir") == "in" and not r.get("dropped")]
    arms = [r for r in arrived if r["type"] == "COMMAND_LONG" and r["fields"].get("command") == 400
            and r["fields"].get("param1") == 1]
    uploads = [r for r in arrived if r["type"] == "MISSION_COUNT"]
    landed = [r for r in records if r.get("event") == "landed"]
    completed = code == 0 and out.get("result") == "completed"
    return {"verdict": "ok" if completed and len(arms) == 1 and len(uploads) == 1 else "wrong", "code": code,
            "result": out.get("result"), "reason": out.get("reason"), "link_outages": out.get("link_outages"),
            "pois": f"{out.get('pois_reached')}/{out.get('pois_total')}", "arms": len(arms),
            "uploads": len(uploads), "landed": len(landed), "duration_s": out.get("duration_s")}


def _summary(case: str, trials: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [t for t in trials if t["verdict"] == "ok"]
    times = [t["seconds"] + (t["verify_s"] or 0) for t in ok if t.get("seconds") is not None]
    reasons = sorted({str(t["reason"]) for t in trials if t["verdict"] == "failed cleanly"})
    return {"case": case, "trials": len(trials), "ok": len(ok),
            "failed_cleanly": sum(t["verdict"] == "failed cleanly" for t in trials),
            "wrong": sum(t["verdict"] == "wrong" for t in trials),
            "median_s": round(statistics.median(times), 3) if times else None, "reasons": reasons,
            "acks_lost": sum(1 for t in ok if t.get("note"))}


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    # --quick (CI) only keeps the benchmark from rotting: tests/test_lossy_links.py judges the trials.
    trials_per_rate = 1 if quick else 20
    outage_trials = 1 if quick else 5
    n = 10 if quick else 100
    rows, details = [], []
    with tempfile.TemporaryDirectory() as tmp:
        mission = write_mission(Path(tmp) / "grid.waypoints", n)
        clean = reference(mission)
        for loss in LOSS_RATES[:1] if quick else LOSS_RATES:
            trials = [upload_trial(mission, clean, loss, seed) for seed in range(1, trials_per_rate + 1)]
            rows.append(_summary(f"upload {n} items, loss:{loss}", trials))
            details += trials
        for loss in () if quick else LOSS_RATES[1:]:
            trials = [upload_trial(mission, clean, loss, seed, options=LOSSY_RADIO)
                      for seed in range(1, max(1, trials_per_rate // 2) + 1)]
            rows.append(_summary(f"upload {n} items, loss:{loss}, {' '.join(LOSSY_RADIO)}", trials))
            details += trials
        for seconds in (1.0,) if quick else (1.0, 4.0):
            trials = [upload_trial(mission, clean, outage=(n // 2, seconds)) for _ in range(outage_trials)]
            rows.append(_summary(f"upload {n} items, {seconds:g} s outage at item {n // 2}", trials))
            details += trials
    flights = [] if quick else [flight_trial("outage:8@50") for _ in range(3)]
    flight_row = {"case": "survey, outage:8@50 (8 s wall, in flight)", "trials": len(flights),
                  "ok": sum(f["verdict"] == "ok" for f in flights), "failed_cleanly": 0,
                  "wrong": sum(f["verdict"] != "ok" for f in flights),
                  "median_s": statistics.median(f["duration_s"] or 0 for f in flights) if flights else None,
                  "reasons": [], "flights": flights}
    if flights:
        rows.append(flight_row)
    from bench.common import Figure
    figures = [Figure("links", r["case"], "bt-exec", [r["median_s"]] if r["median_s"] is not None else [],
                      extra={k: v for k, v in r.items() if k not in ("case",)}) for r in rows]
    save("links", figures, notes=[json.dumps(d) for d in details if d["verdict"] != "ok"][:20])
    lines = [[r["case"], str(r["trials"]), f"{r['ok']}", f"{r['failed_cleanly']}", f"{r['wrong']}",
              "" if r["median_s"] is None else f"{r['median_s']:.2f} s", "; ".join(r["reasons"])[:80]]
             for r in rows]
    return table("Lossy and broken links (simulator; upload with read-back, default timeouts)",
                 ["case", "trials", "ok", "failed cleanly", "wrong", "median (ok)", "reasons"], lines)


if __name__ == "__main__":
    print(run(quick="--quick" in sys.argv))
