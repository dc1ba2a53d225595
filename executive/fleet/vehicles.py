"""What the coordinator knows of one vehicle: its executive, the PoIs it was given (by the number its own run
keeps for each), what it reached, and its state as its onboard API last told it, polled in a thread of its own."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any

from executive.api.client import ApiError
from executive.fleet import runtime
from executive.fleet.executives import Executive
from executive.schema.clock import monotonic

POLL_S = 0.25  # 4 reads a second: well within the API's 20 (executive.api.server)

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
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _stop: threading.Event = field(default_factory=threading.Event, repr=False)

    def as_record(self) -> dict[str, Any]:
        return {"name": self.name, "numbers": self.numbers, "assigned": self.assigned,
                "reached": sorted(self.reached), "status": self.status, "reason": self.reason,
                "exit_code": self.exit_code}

    def restore(self, record: dict[str, Any]) -> None:
        self.numbers, self.assigned = list(record["numbers"]), list(record["assigned"])
        self.reached = set(record["reached"])
        self.status, self.reason, self.exit_code = record["status"], record["reason"], record.get("exit_code")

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
            runtime.wait(self._stop, POLL_S)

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
