"""One vehicle of a fleet on the stepped clock: its simulated autopilot, and its Flight as an actor of the fleet's
scheduler (executive.fleet.scheduler), flown as ``bt-exec run`` flies it (executive.flight.flight.Flight).

It is the Flight's ``stepped`` (executive.flight.flight.Stepping): the link's port over the simulator's memory
transport, and the runner's waits made of the scheduler's steps. Each step the simulator flies and the link takes
what arrived (executive.campaign.stepped.SteppedFlight.step), for every vehicle before the actors run.
"""

from __future__ import annotations

import io
import json
import logging
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from executive.campaign.stepped import _LoopbackPort
from executive.fleet.in_process import InProcessApi
from executive.fleet.scheduler import Actor, Scheduler

log = logging.getLogger("bt_exec.fleet")


class _Port(_LoopbackPort):
    """The loopback port, which a killed executive's end goes silent on: it neither reads nor writes."""

    dead = False

    def recv(self, n: int | None = None) -> bytes:
        return b"" if self.dead else super().recv(n)

    def write(self, buf: bytes) -> None:
        if not self.dead:
            super().write(buf)


class SteppedVehicle:
    """The simulator ``bt-exec sim`` would start with ``sim_args`` (in memory), and its flight once started."""

    def __init__(self, name: str, folder: Path, scheduler: Scheduler, sim_args: list[str]) -> None:
        from executive.sim.cli import build, parser
        self.name, self.scheduler = name, scheduler
        self.sim = build(parser().parse_args(sim_args), memory=True)
        self.url = self.sim.transport.url
        self.api = InProcessApi(name, scheduler)
        self.out, self.err = folder / f"{name}.out.json", folder / f"{name}.err.log"
        self.log, self.tlog = folder / f"{name}.flight.jsonl", folder / f"{name}.tlog"
        self.on_limit: Callable[[str], None] | None = None
        self.link: Any = None
        self._port: _Port | None = None
        self.actor: Actor | None = None
        self.flight: Any = None
        self.killed = False
        self.grounded_or_dead = False
        self._at_rest = False
        self._err_stream = io.StringIO()
        self._handler = _OwnLog(self, self._err_stream)
        logging.getLogger().addHandler(self._handler)
        self.out.write_text("")

    # -- Stepping (executive.flight.flight) -----------------------------------------
    def port(self, source_system: int, source_component: int) -> Any:
        self._port = _Port(self.sim.transport, source_system, source_component)
        return self._port

    def attach(self, link: Any) -> None:
        self.link = link

    def until(self, done: Callable[[], bool], timeout_s: float) -> bool:
        return self.scheduler.until(done, timeout_s)

    def wait(self, event: threading.Event, timeout_s: float) -> bool:
        return self.scheduler.until(event.is_set, timeout_s)

    # -- its flight -------------------------------------------------------------------
    def start(self, mission_file: Path, limit_s: float) -> None:
        self.actor = self.scheduler.spawn(f"vehicle {self.name}", lambda: self._fly(mission_file, limit_s),
                                          owner=self, board=True)
        self.api.actor = self.actor

    def _fly(self, mission_file: Path, limit_s: float) -> None:
        from executive.flight.flight import Flight, FlightError
        from executive.flight.leaves import leaves
        from executive.flight.mission_file import load_mission
        from executive.flight.options import FlightOptions
        from executive.schema.yaml_source import Problems
        try:
            loaded = load_mission(mission_file, leaves())
        except Problems as exc:
            for e in exc.errors:
                self._err_stream.write(f"{e}\n")
            return
        options = FlightOptions(log=str(self.log), tlog=str(self.tlog), time_limit_s=limit_s, connect=self.url)
        self.flight = Flight(loaded, options, self, serve=self.api.serve)
        try:
            end = self.flight.fly()
        except FlightError as exc:
            self._err_stream.write(f"bt-exec: {exc}\n")
            return
        self.out.write_text(json.dumps(end.result.summary()) + "\n")  # as `bt-exec run --json` prints it

    def request_stop(self, reason: str) -> None:
        if self.flight is not None:
            self.flight.request_stop(reason)

    def limit(self, limit_s: float) -> None:
        if self.on_limit is not None:
            on_limit, self.on_limit = self.on_limit, None
            on_limit(f"the flight did not end within {limit_s:g} s of simulated time")

    def kill(self, scheduler: Scheduler) -> None:
        """kill -9: no more ticks, its API refuses, its link silent; the simulator flies on."""
        self.killed = self.api.killed = True
        if self._port is not None:
            self._port.dead = True
        if self.actor is not None:
            scheduler.kill(self.actor)

    # -- each step ------------------------------------------------------------------------
    def step(self, step_s: float) -> None:
        self.sim.step(step_s, timeout=0.0)
        if self.killed or (self.actor is not None and self.actor.finished):
            # Nobody reads it any more: killed, or its run over (its link closed), as `bt-exec run`'s process has
            # exited; pumped on, the closed link had logged a reboot or an outage of its simulator into the run's
            # stderr after its end.
            self.sim.transport.outbox.clear()
        elif self.link is not None:
            self.link.pump()

    def done(self) -> bool:
        """Its flight over (or killed) and its vehicle disarmed on the ground."""
        flown = self.actor is None or self.actor.finished
        model = self.sim.model
        return self.grounded_or_dead or (flown and not model.armed and not model.flying)

    def at_rest(self) -> bool:
        """Done, for good: no executive will hear it again (its link closed, its tlog ended) and a disarmed
        autopilot on the ground does nothing of itself, so its simulator is stepped no more (a fifth of a fleet
        mission's steps were of such vehicles, waiting for the others to land)."""
        if not self._at_rest and self.actor is not None and self.done():
            self._at_rest = True
        return self._at_rest

    def close(self) -> None:
        logging.getLogger().removeHandler(self._handler)
        self.err.write_text(self._err_stream.getvalue())
        self.sim.trace.close()
        self.sim.transport.close()


class _OwnLog(logging.StreamHandler):  # type: ignore[type-arg]
    """The vehicle's own log lines, as ``bt-exec run`` writes them to its stderr (NAME.err.log)."""

    def __init__(self, vehicle: SteppedVehicle, stream: io.StringIO) -> None:
        super().__init__(stream)
        self.vehicle = vehicle
        self.setLevel(logging.INFO)
        self.setFormatter(logging.Formatter("%(asctime)s %(levelname)-7s %(name)s: %(message)s", "%H:%M:%S"))

    def emit(self, record: logging.LogRecord) -> None:
        if self.vehicle.scheduler.owner is self.vehicle:
            super().emit(record)
