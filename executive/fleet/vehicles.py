"""What the coordinator knows of one vehicle: its executive, the PoIs it was given (by the number its own run
keeps for each), what it reached, and its state as its onboard API last told it, polled in a thread of its own."""

from __future__ import annotations

import itertools
import json
import threading
from dataclasses import dataclass, field
from typing import Any

from executive.api.client import ApiError
from executive.fleet import runtime
from executive.fleet.executives import Executive
from executive.schema.clock import monotonic, wall

POLL_S = 0.25  # 4 reads a second: well within the API's 20 (executive.api.server)
CLOCK_SAMPLES = 400  # (wall, autopilot) pairs kept per vehicle: every other one dropped beyond it
# The first poll's clock sample can come just after the release (the release follows the first answer, which may
# not yet tell the autopilot's time): that far before the first sample, the clock is reckoned back from it.
RELEASE_GRACE_S = 2.0

# What the coordinator calls a vehicle: the page's states (FLEET.md).
STARTING, READY, FLYING, PAUSED, DROPPED_OUT, LANDED, COMPLETED, UNREACHABLE, IDLE = (
    "starting", "ready", "flying", "paused", "dropped_out", "landed", "completed", "unreachable", "idle")


@dataclass
class VehicleTrack:
    name: str
    index: int
    executive: Executive | None
    numbers: list[int] = field(default_factory=list)  # numbers[n - 1]: the fleet's PoI its PoI n is (-1: its own)
    assigned: list[int] = field(default_factory=list)  # the fleet's PoIs given to it, in order
    reached: set[int] = field(default_factory=set)  # the fleet's PoIs it reached
    status: str = STARTING
    reason: str | None = None
    state: dict[str, Any] | None = None
    last_ok: float = 0.0  # monotonic() of its API's last answer
    first_ok: float | None = None
    held_by: str | None = None  # held by the separation watch, giving way to this vehicle
    dropped_at: float | None = None
    exit_code: int | None = None
    result: dict[str, Any] | None = None  # its run's own summary
    track: list[list[float]] = field(default_factory=list)
    # Its autopilot's own clock (the API's telemetry autopilot_time_s, GLOBAL_POSITION_INT.time_boot_ms) against
    # the coordinator's time.time(): the flight's seconds where SITL or the simulator run faster than the wall.
    clock: list[list[float]] = field(default_factory=list)
    landed_clock: float | None = None  # its autopilot's seconds when it last went from armed to disarmed
    _armed: bool = field(default=False, repr=False)
    # The clock as the record keeps it (to the millisecond), and the list it was made of: the record is saved
    # every second, so each pair is rounded once, not at every save.
    _clock_record: tuple[list[list[float]], list[list[float]]] = field(default_factory=lambda: ([], []), repr=False)
    # The rounded clock as JSON (its items, without the brackets), and the list and how many of its pairs that is.
    _clock_json: tuple[list[list[float]], int, str] = field(default_factory=lambda: ([], 0, ""), repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _stop: threading.Event = field(default_factory=threading.Event, repr=False)

    def as_record(self) -> dict[str, Any]:
        return {"name": self.name, "numbers": self.numbers, "assigned": self.assigned,
                "reached": sorted(self.reached), "status": self.status, "reason": self.reason,
                "exit_code": self.exit_code, "clock": self._rounded_clock(),
                "landed_clock": self.landed_clock}

    def record_json(self) -> str:
        """``json.dumps(as_record(), default=str)``, each pair of the clock (most of the record, which is saved
        every second) encoded once."""
        record = self.as_record()
        rounded = self._clock_record[1]
        made, count, text = self._clock_json
        if made is not rounded or count > len(rounded):
            made, count, text = rounded, 0, ""
        if count < len(rounded):
            more = json.dumps(rounded[count:])[1:-1]
            text = f"{text}, {more}" if text else more
            self._clock_json = (made, len(rounded), text)
        return "{" + ", ".join(f"{json.dumps(k)}: " + (f"[{text}]" if k == "clock" else json.dumps(v, default=str))
                               for k, v in record.items()) + "}"

    def _rounded_clock(self) -> list[list[float]]:
        made, rounded = self._clock_record
        if made is not self.clock or len(rounded) > len(self.clock):  # thinned or started again: a new list
            made, rounded = self.clock, []
        rounded.extend([round(w, 3), round(a, 3)] for w, a in self.clock[len(rounded):])
        self._clock_record = (made, rounded)
        return list(rounded)

    def restore(self, record: dict[str, Any]) -> None:
        self.numbers, self.assigned = list(record["numbers"]), list(record["assigned"])
        self.reached = set(record["reached"])
        self.status, self.reason, self.exit_code = record["status"], record["reason"], record.get("exit_code")
        self.clock = [list(map(float, pair)) for pair in record.get("clock") or ()]
        self.landed_clock = record.get("landed_clock")

    # -- polling -------------------------------------------------------------
    def start_polling(self) -> None:
        if self.executive is None:
            return
        runtime.spawn(f"fleet {self.name}", self._poll)

    def stop_polling(self) -> None:
        self._stop.set()

    def _poll(self) -> None:
        assert self.executive is not None
        api = self.executive.client(timeout_s=2.0)
        while not self._stop.is_set():
            try:
                state = api.state()
            except ApiError:
                state = None
            if state is not None:
                with self._lock:
                    self.state = state
                    self.last_ok = monotonic()
                    if self.first_ok is None:
                        self.first_ok = self.last_ok
                    self._track(state.get("telemetry"))
                    self.clock_sample(state.get("telemetry"), wall())
            runtime.wait(self._stop, POLL_S)

    def clock_sample(self, telemetry: dict[str, Any] | None, wall: float) -> None:
        """Its autopilot's seconds at ``wall`` (time.time()), and its landing by that clock."""
        seconds = (telemetry or {}).get("autopilot_time_s")
        if seconds is None:
            return
        armed = bool((telemetry or {}).get("armed"))
        if self._armed and not armed:
            self.landed_clock = float(seconds)
        self._armed = armed
        if self.clock and seconds < self.clock[-1][1]:  # its autopilot restarted: its clock no longer says it
            self.clock, self.landed_clock = [], None
        self.clock.append([wall, float(seconds)])
        if len(self.clock) > CLOCK_SAMPLES:
            self.clock = self.clock[:1] + self.clock[1:-1:2] + self.clock[-1:]

    def flown_s(self, released_at: float, ended_at: float | None = None) -> float | None:
        """Its flight from the release (time.time()) to its landing, in its autopilot's own seconds (the end of
        the fleet's flight, ``ended_at``, if it has not landed); None where its clock does not cover it."""
        if not self.clock or released_at < self.clock[0][0] - RELEASE_GRACE_S:
            return None
        start = _at(self.clock, released_at)
        if self.landed_clock is not None and self.landed_clock >= start:
            return self.landed_clock - start
        return _at(self.clock, ended_at if ended_at is not None else self.clock[-1][0]) - start

    def _track(self, telemetry: dict[str, Any] | None) -> None:
        if not telemetry or telemetry.get("lat_deg") is None or not telemetry.get("armed"):
            return
        point = [round(telemetry["lat_deg"], 7), round(telemetry["lon_deg"], 7)]
        if not self.track or self.track[-1] != point:
            self.track.append(point)
            if len(self.track) > 4000:
                self.track = self.track[::2]

    def snapshot(self) -> tuple[dict[str, Any] | None, float]:
        with self._lock:
            return self.state, self.last_ok

    # -- what the state says ---------------------------------------------------
    def reached_now(self, state: dict[str, Any] | None = None) -> set[int]:
        """The fleet's PoIs this vehicle has reached, by its own count (the API's progress)."""
        state = state if state is not None else self.state
        numbers = set(((state or {}).get("progress") or {}).get("reached") or ())
        return {self.numbers[n - 1] for n in numbers if 0 < n <= len(self.numbers) and self.numbers[n - 1] >= 0}

    def emergency(self) -> str | None:
        return (((self.state or {}).get("emergency") or {}).get("in_charge")) or None

    def telemetry(self) -> dict[str, Any] | None:
        return (self.state or {}).get("telemetry")

    def left(self) -> list[int]:
        """Its PoIs not yet reached, in its order."""
        return [i for i in self.assigned if i not in self.reached]

    def flying(self) -> bool:
        return self.status in (FLYING, PAUSED)


def _at(clock: list[list[float]], wall: float) -> float:
    """The autopilot's seconds at ``wall``, between the two samples around it (the last one's, after it; before
    the first, back from it at the rate of the first two)."""
    for (w0, a0), (w1, a1) in itertools.pairwise(clock):
        if w0 <= wall <= w1:
            return a0 + (a1 - a0) * ((wall - w0) / (w1 - w0) if w1 > w0 else 0.0)
    if wall >= clock[-1][0]:
        return clock[-1][1]
    (w0, a0), (w1, a1) = clock[0], clock[min(1, len(clock) - 1)]
    return max(0.0, a0 - (w0 - wall) * ((a1 - a0) / (w1 - w0) if w1 > w0 else 1.0))
