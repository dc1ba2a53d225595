"""Emergency reaction latency: a critical battery in flight to the executive's LAND, stamped at the autopilot.

Each trial flies the flagship survey (``missions/survey.yaml``, its own tree and emergency branches) against the
simulator in its own process. Once the vehicle is airborne and a random fraction of a tick period has passed, a
PARAM_SET of ``BATT_CAPACITY`` to 1 mAh (how the SITL tests drain ArduCopter's battery: the charge already used
exceeds the pack, so the remaining charge reads 0 %) makes the next SYS_STATUS report a critical battery. Both
ends are stamped by the simulator on its monotonic clock, from its trace: the first SYS_STATUS or BATTERY_STATUS
below the critical threshold leaving it, and the executive's LAND (DO_SET_MODE, SET_MODE or NAV_LAND) arriving.
The executive runs in this process with one link kept across trials; each trial is a fresh
:class:`~executive.flight.flight.Flight` flown over it (``fly(link)``). The capacity is put back (as a pack so
large that the charge used so far leaves it full) and the vehicle is on the ground, disarmed, before the next.

On ArduCopter SITL (``../shared/ardupilot-sitl``, speed-up 10), when present, a few trials at each rate: the
executive connects through a wire tap in its own process (``bench/tap.py``) that stamps both ends, and a ground
station on SERIAL1 sets ``BATT_CAPACITY``, one flight per trial.

    .venv/bin/python -m bench reaction            # 200 trials at 10 Hz and at 2 Hz, and 5 on SITL
"""

from __future__ import annotations

import json
import logging
import random
import statistics
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from bench.common import Figure, save, table

ROOT = Path(__file__).resolve().parent.parent
CRITICAL_PCT = 10.0  # BatteryCritical's default, the survey's threshold
LAND = 9  # ArduCopter's LAND custom mode
BATTERY_MESSAGES = ("SYS_STATUS", "BATTERY_STATUS")


def _param_set(link: Any, name: str, value: float) -> None:
    link.send(link.mav.param_set_encode(link.target_system, link.target_component, name.encode(), value,
                                        9))  # MAV_PARAM_TYPE_REAL32


def _wait(predicate: Any, timeout_s: float, what: str) -> None:
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            raise RuntimeError(f"timed out waiting for {what}")
        time.sleep(0.01)


def _is_land(record: dict[str, Any]) -> bool:
    f = record.get("fields", {})
    if record["type"] == "COMMAND_LONG" or record["type"] == "COMMAND_INT":
        return f.get("command") == 21 or (f.get("command") == 176 and int(f.get("param2", -1)) == LAND)
    return record["type"] == "SET_MODE" and f.get("custom_mode") == LAND


def _is_land_fields(name: str, f: dict[str, Any]) -> bool:
    return _is_land({"type": name, "fields": f})


def tapped_latencies(records: list[tuple[float, str, str, dict[str, Any]]], drains: list[float]) -> list[float]:
    """Per drain (its ``time.monotonic()``), seconds from the first critical battery message after it to the
    executive's LAND, from a tap's records. (At boot ArduCopter may report 0 % before its monitor has a
    reading: only what follows a drain counts.)"""
    out: list[float] = []
    for drained_at in drains:
        sent_at: float | None = None
        for t, direction, name, fields in records:
            if t < drained_at:
                continue
            if direction == "down" and name in BATTERY_MESSAGES and sent_at is None \
                    and 0 <= fields.get("battery_remaining", 100) < CRITICAL_PCT:
                sent_at = t
            elif direction == "up" and sent_at is not None and _is_land_fields(name, fields):
                out.append(t - sent_at)
                break
    return out


def latencies(trace: Path) -> list[float]:
    """Per trial, seconds from the first critical battery message out to the first LAND in, from a sim trace."""
    out: list[float] = []
    drained = False
    sent_at: float | None = None
    with open(trace) as f:
        for line in f:
            r = json.loads(line)
            kind, direction = r.get("type"), r.get("dir")
            if direction == "in" and kind == "PARAM_SET" and r["fields"].get("param_id") == "BATT_CAPACITY":
                drained = r["fields"]["param_value"] < 2
                sent_at = None
            elif drained and direction == "out" and sent_at is None and kind in BATTERY_MESSAGES \
                    and not r.get("dropped") and 0 <= r["fields"].get("battery_remaining", 100) < CRITICAL_PCT:
                sent_at = r["wall"]
            elif drained and direction == "in" and sent_at is not None and _is_land(r):
                out.append(r["wall"] - sent_at)
                drained, sent_at = False, None
    return out


def _fly(link: Any, tick_hz: float, trials: int, rng: random.Random, set_capacity: Callable[[float], None],
         full: float, timeout_s: float) -> tuple[list[float], list[str]]:
    """Fly ``trials`` surveys, each drained to critical once airborne: when each drain was asked for
    (``time.monotonic()``), and what went other than expected."""
    from executive.cli.inputs import leaves
    from executive.flight.flight import Flight, FlightEnd
    from executive.flight.mission_file import load_mission
    from executive.flight.options import FlightOptions

    mission = load_mission(ROOT / "missions" / "survey.yaml", leaves())
    store, problems, drains = link.store, [], []
    for n in range(trials):
        flight = Flight(mission, FlightOptions(tick_hz=tick_hz))
        ended: list[FlightEnd] = []
        thread = threading.Thread(target=lambda flight=flight, ended=ended: ended.append(flight.fly(link)),
                                  daemon=True)
        thread.start()
        try:
            _wait(lambda: (s := store.snapshot()).armed and (s.alt_rel_m or 0) > 3, timeout_s, "take-off")
            time.sleep(rng.uniform(0.0, 1.0 / tick_hz))  # any phase of the tick
            drains.append(time.monotonic())
            set_capacity(1.0)
            thread.join(timeout_s)
            if thread.is_alive():
                flight.request_stop("benchmark trial over time")
                thread.join(10)
                problems.append(f"trial {n}: the tree did not end")
            elif ended and ended[0].result.summary().get("emergency") != "battery_critical":
                summary = ended[0].result.summary()
                problems.append(f"trial {n}: ended {summary.get('result')} ({summary.get('reason')})")
            elif not ended:
                problems.append(f"trial {n}: the flight raised (see its traceback above)")
        finally:
            set_capacity(full)
            _wait(lambda: not store.snapshot().armed, timeout_s, "disarm")
            _wait(lambda: (store.snapshot().battery_remaining_pct or 0) > 50, 20, "the battery put back")
    return drains, problems


def _trials(tick_hz: float, trials: int, rng: random.Random) -> tuple[list[float], list[str]]:
    from executive.flight.connect import open_link
    from executive.mavlink.link_config import LinkConfig
    from executive.sim.process import SimProcess

    trace = Path(tempfile.mkdtemp(prefix="bench-reaction-")) / "trace.jsonl"
    sim = SimProcess(["--speedup", "50", "--gps-delay", "0", "--prearm", "0", "--trace", str(trace)])
    link = None
    try:
        link = open_link(LinkConfig(url=sim.url, connect_timeout_s=10))
        _wait(lambda: (link.store.snapshot().battery_remaining_pct or 0) > 90, 10, "the battery stream")
        # Put back as a 1000 Ah pack: the simulator's battery drains 50× faster too, and the charge used in
        # earlier trials must read as a full pack again.
        _, problems = _fly(link, tick_hz, trials, rng, lambda mah: _param_set(link, "BATT_CAPACITY", mah), 1e6, 60)
    finally:
        if link is not None:
            link.close()
        sim.stop()
    return latencies(trace), problems


def _sitl_trials(tick_hz: float, trials: int, rng: random.Random) -> tuple[list[float], list[str]]:
    import sys
    sys.path.insert(0, str(ROOT))
    from bench.tap import Tap
    from executive.flight.connect import open_link
    from executive.mavlink.link_config import LinkConfig
    from tests.sitl.conftest import GroundStation, Sitl

    sitl = Sitl(Path(tempfile.mkdtemp(prefix="bench-reaction-sitl-")), speedup=10)
    tap = Tap("tcp", ("127.0.0.1", sitl.base), kept=(*BATTERY_MESSAGES, "COMMAND_LONG", "COMMAND_INT", "SET_MODE"))
    link = gcs = None
    try:
        link = open_link(LinkConfig(url=tap.url, connect_timeout_s=20))
        gcs = GroundStation(sitl.gcs_url)
        full = gcs.get_param("BATT_CAPACITY") or 5100.0
        drains, problems = _fly(link, tick_hz, trials, rng, lambda mah: gcs.set_param("BATT_CAPACITY", mah), full,
                                120)
        return tapped_latencies(tap.records(), drains), [f"SITL {p}" for p in problems]
    finally:
        if gcs is not None:
            gcs.close()
        if link is not None:
            link.close()
        tap.stop()
        sitl.stop()


def _figure(case: str, got: list[float], rows: list[list[str]]) -> Figure:
    fig = Figure("reaction", case, "bt-exec", seconds=got)
    if got:
        q = statistics.quantiles(got, n=100, method="inclusive") if len(got) > 1 else got * 99
        fig.extra = {"p50_ms": round(statistics.median(got) * 1e3, 2), "p99_ms": round(q[98] * 1e3, 2),
                     "max_ms": round(max(got) * 1e3, 2), "trials": len(got)}
        rows.append([case, f"{len(got)}", f"{fig.extra['p50_ms']} ms", f"{fig.extra['p99_ms']} ms",
                     f"{fig.extra['max_ms']} ms"])
    else:
        rows.append([case, "0", "no trial measured", "", ""])
    return fig


def run(quick: bool = False, runs: int = 5, peers: list[str] | None = None) -> str:
    quiet = logging.getLogger("bt_exec")
    quiet.addHandler(logging.NullHandler())  # the trials' EMERGENCY lines are expected, not news
    quiet.propagate = False
    trials = 1 if quick else 200  # --quick: that each case still runs (a trial is a take-off and a landing)
    rng = random.Random(12)
    figures, rows, notes = [], [], []
    sitl = (ROOT.parent / "shared" / "ardupilot-sitl" / "arducopter").exists() and not quick
    for where, trials_here, trial in (("simulator", trials, _trials), ("ArduCopter SITL", 5, _sitl_trials)):
        if where == "ArduCopter SITL" and not sitl:
            notes.append("ArduCopter SITL left out" + (" (--quick)" if quick else ": ../shared/ardupilot-sitl absent"))
            continue
        for hz in (10.0, 2.0):
            case = f"{where}, tick {hz:g} Hz, {trials_here} trials"
            try:
                got, problems = trial(hz, trials_here, rng)
            except Exception as exc:  # a benchmark reports what failed; it never hides it
                fig = Figure("reaction", case, "bt-exec", error=f"{type(exc).__name__}: {exc}"[:160])
                figures.append(fig)
                rows.append([case, "failed", fig.error or "", "", ""])
                continue
            notes += problems
            figures.append(_figure(case, got, rows))
    save("reaction", figures, notes)
    text = table("Critical battery → LAND, stamped at the autopilot (the simulator's trace, or a tap before SITL)",
                 ["case", "measured", "p50", "p99", "max"], rows)
    return text + ("\n  " + "\n  ".join(notes[:10]) if notes else "")
