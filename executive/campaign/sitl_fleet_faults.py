"""A fleet world's faults on real autopilots: what of each vehicle's simulator faults and of the fleet's own faults
SITL can be made to do, and the doing of them.

Each vehicle's faults are caused as a single SITL flight's are (executive.sitl.faults): on ArduCopter the link's
through a relay on SERIAL0, the rest from a ground station on SERIAL1, timed by the autopilot's own clock
(SYSTEM_TIME); on PX4 the link's through a UDP relay on its API link, timed by PX4's own clock (its stream's
``time_boot_ms``), and a ground station on its GCS link lowers its simulated pack (``SIM_BAT_MIN_PCT``) or switches
its mode, on PX4's seconds (the speed-up's worth a wall second). A simulator fault's time is the simulator's, from
its first message, in a world whose release comes at ``release_s`` of it (executive.campaign.fleet_world: the
last vehicle's fix, and a few seconds); SITL's release comes when it comes (its executives' start-up on the
machine's clock: 100 s of ArduCopter's time and more), so each fault is caused as long after the real release as
it was after the world's (one due before it, at the release). The fleet's faults, timed from the fleet's release,
act on the processes: an executive killed with SIGKILL, an executive stopped (SIGSTOP) and continued (SIGCONT)
for a silent API, the coordinator killed with SIGKILL and another started with ``--attach``.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from executive.campaign.fleet_world import FleetFault
from executive.sim.faults import Fault, parse_fault
from executive.sitl.faults import AutopilotTime

# What each SITL can be made to do from outside it (the rest are the simulator's own: a gust's push; answers a
# real autopilot gives of itself: refusals, odd acks, nacks, duplicated or late answers; a reboot, which
# ArduCopter refuses while armed and PX4 SITL refuses always).
ARDUCOPTER_KINDS = ("battery", "gps", "mode", "outage", "loss", "garbage")
PX4_KINDS = ("battery", "mode", "outage", "loss", "garbage")  # its link's through a UDP relay (UdpFaultRelay)
LINK_KINDS = ("outage", "loss", "garbage")
FLEET_KINDS = ("executive_killed", "api_silent", "coordinator_restart")


@dataclass(frozen=True)
class Skipped:
    """A fault of the world this target does not cause, and why."""

    vehicle: str | None
    fault: str
    why: str

    def as_json(self) -> dict[str, Any]:
        return {"event": "skipped", "vehicle": self.vehicle, "fault": self.fault, "why": self.why}


def split_faults(personality: str, specs: Sequence[str], vehicle: str) -> tuple[list[Fault], list[Skipped]]:
    """A vehicle's simulator faults: those its SITL can take, and those it cannot (with the reason)."""
    able = PX4_KINDS if personality == "px4" else ARDUCOPTER_KINDS
    taken, skipped = [], []
    for spec in specs:
        fault = parse_fault(spec)
        if fault.after_arming:
            skipped.append(Skipped(vehicle, spec, "a fault in a SITL fleet is timed from the release (@T), not from "
                                                  "arming (@armed+S)"))
        elif fault.kind in able:
            taken.append(fault)
        else:
            who = "PX4 SITL" if personality == "px4" else "ArduCopter SITL"
            why = {"push": "nothing outside SITL moves the vehicle",
                   "reboot": "ArduCopter refuses MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN while armed; PX4 SITL always"}
            skipped.append(Skipped(vehicle, spec, why.get(fault.kind, f"{who} in a fleet cannot be made to "
                                                                      f"do {fault.kind}")))
    return taken, skipped


class ReleaseTime(AutopilotTime):
    """The world's seconds on one autopilot: ``release_s`` at the fleet's release, and on from there by the
    autopilot's own clock (None before the release)."""

    def __init__(self, speedup: float, release_s: float) -> None:
        super().__init__(speedup)
        self.release_s = release_s
        self._release_seen = False
        self._released: float | None = None

    def release(self) -> None:
        self._release_seen = True

    def now(self) -> float | None:
        t = super().now()
        if t is None or not self._release_seen:
            return None
        if self._released is None:  # the autopilot's time at the release (or when first heard after it)
            self._released = t
        return t - self._released + self.release_s


class Px4Faults:
    """A PX4's battery and mode faults, from a ground station on its GCS link, at the world's seconds: ``release_s``
    at the fleet's release, ``speedup`` of them a wall second from there."""

    def __init__(self, gcs_url: str, faults: list[Fault], speedup: float, release_s: float) -> None:
        from executive.sitl.ground_station import GroundStation
        self._faults = sorted(faults, key=lambda f: f.at or 0.0)
        self._speedup = speedup
        self._release_s = release_s
        self._released: float | None = None
        self._stop = threading.Event()
        self.events: list[dict[str, Any]] = []
        self.gcs = GroundStation(gcs_url)
        self._thread = threading.Thread(target=self._run, daemon=True, name="px4-fleet-faults")
        self._thread.start()

    def release(self) -> None:
        self._released = time.monotonic()

    def _run(self) -> None:
        while self._faults and not self._stop.wait(0.1):
            if self._released is None:
                continue
            t = (time.monotonic() - self._released) * self._speedup + self._release_s
            while self._faults and t >= (self._faults[0].at or 0.0):
                fault = self._faults.pop(0)
                event: dict[str, Any] = {"autopilot_s": round(t, 2), "event": fault.kind, "value": fault.value}
                try:
                    if fault.kind == "battery":
                        event.update(self.gcs.force_battery_low(float(fault.value)))
                    else:
                        event["result"] = self.gcs.set_mode(str(fault.value))
                except (RuntimeError, KeyError, OSError) as exc:
                    event["problem"] = str(exc)
                self.events.append(event)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.gcs.close()


def signal_executive(pid: int | None, sig: signal.Signals) -> str | None:
    """``sig`` to an executive's process; what went wrong, or None."""
    if pid is None:
        return "no process known for it"
    try:
        os.kill(pid, sig)
    except ProcessLookupError:
        return "its process had ended"
    return None


def fleet_fault_json(f: FleetFault) -> dict[str, Any]:
    return {"kind": f.kind, "at_s": f.at_s, "vehicle": f.vehicle, "duration_s": f.duration_s}
