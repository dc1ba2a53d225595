"""A campaign's flight against a real ArduCopter: ArduPilot's firmware built as SITL, one instance per flight.

Each flight starts its own ``arducopter`` (a fresh vehicle, ``-w``) in the flight's folder, on a free base port,
at the flight's home, with the flight's parameters, at a speed-up (10 by default). The executive flies it on the
machine's clock through the fault relay on SERIAL0; a ground station on SERIAL1 causes the rest of its faults
(executive.sitl.faults).
"""

from __future__ import annotations

import contextlib
import json
import shlex
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from executive.campaign.schedule import FlightSpec
from executive.sim.faults import parse_fault
from executive.sitl.arducopter import SPEEDUP, ArduCopterSitl
from executive.sitl.faults import AutopilotTime, FaultRelay, GroundStationFaults

FAULTS_LOG = "sitl-faults.jsonl"


# -- a flight ----------------------------------------------------------------------------------------------------
# What a real ArduCopter can be made to do from outside it: the rest are the simulator's own (a gust's push, and
# answers a real autopilot gives of itself: refusals, odd acks, a nack, duplicated requests).
SITL_FAULT_KINDS = ("battery", "gps", "mode", "outage", "loss", "garbage")
DEFAULT_HOME = (-30.0722, -51.1200, 10.0)


@dataclass(frozen=True)
class SitlTarget:
    """A campaign's flights against ArduCopter SITL from ``folder`` (None: :func:`sitl_folder`), at ``speedup``."""

    folder: str | None = None
    speedup: float = SPEEDUP
    campaign_args: tuple[str, ...] = ()  # the campaign's mission and settings, for the command that flies again
    name = "ardupilot-sitl"
    # SITL's quad, not the mission's aircraft: flying the survey it used 6.0 mAh a second of its 3300 (BATT_CAPACITY
    # in copter.parm), 9 minutes on a full pack where the mission's estimate says 15. Left at 15, 8 of 20 flights of
    # seed 40 with no battery fault drawn ran down to battery_critical on routes PlanRoute had accepted.
    parameters: ClassVar[dict[str, Any]] = {"endurance_min": 9.0}

    def replay(self, spec: FlightSpec) -> str:
        """The command that flies ``spec`` again against SITL: its campaign, that flight only."""
        return shlex.join(["bt-exec", "campaign", *self.campaign_args, "--only", str(spec.number),
                           "-o", f"again-{spec.number}"])

    @contextlib.contextmanager
    def session(self, spec: FlightSpec, where: Path) -> Iterator[str]:
        """SITL, its relay and its ground station for ``spec``, in ``where``; the URL the executive connects to.
        What the faults did is written to ``sitl-faults.jsonl`` at the end."""
        faults = [parse_fault(f) for f in spec.faults]
        unknown = [f.kind for f in faults if f.kind not in SITL_FAULT_KINDS]
        if unknown:
            raise ValueError(f"ArduCopter SITL cannot take the faults {', '.join(unknown)}")
        if any(f.after_arming for f in faults):
            raise ValueError("ArduCopter SITL's faults are timed from its start (@T), not from arming (@armed+S)")
        params = dict(p.split("=", 1) for p in spec.params)
        workdir = where / "sitl"  # eeprom.bin, logs/ (its own dataflash logs), arducopter.log
        workdir.mkdir(exist_ok=True)
        sitl = ArduCopterSitl(workdir, spec.home or DEFAULT_HOME, self.speedup, params,
                              Path(self.folder) if self.folder else None)
        clock = AutopilotTime(self.speedup)
        relay = FaultRelay(sitl.base, clock, faults, spec.seed)
        ground = GroundStationFaults(sitl.gcs_url, clock, faults)
        try:
            yield relay.url
        finally:
            ground.close()
            relay.close()
            sitl.stop()
            with open(where / FAULTS_LOG, "w") as out:
                for event in sorted(ground.events + relay.events, key=lambda e: e["autopilot_s"]):
                    out.write(json.dumps(event) + "\n")
                out.write(json.dumps({"relay": relay.counts}) + "\n")

    def time_limit_s(self, simulated_s: float) -> float:
        """The executive's seconds in which ``simulated_s`` of SITL's time pass."""
        return simulated_s / self.speedup
