"""A fleet mission on the stepped clock, in one process: every vehicle's simulator and Flight and the coordinator
on one simulated time, so that a fleet mission repeats byte for byte (every tlog, flight log and coordinator log).

Each vehicle is what ``bt-exec fleet --sim`` starts: its own simulated autopilot (personality, system id, home,
faults), its mission as the coordinator writes it (the gated tree, its parameters, its layer, its share of the
work) flown by executive.flight.flight.Flight as ``bt-exec run`` flies it, its onboard API called in this process
(executive.fleet.in_process). The coordinator is executive.fleet.coordinator's, on the runtime of the scheduler
(executive.fleet.scheduler), and the run folder holds the files ``bt-exec fleet --out`` writes.

The fleet's faults: ``executive_killed`` (that flight stops dead; its simulator flies on with what it has, as an
autopilot does with its ground station gone), ``api_silent`` (its API answers nothing for ``duration_s``) and
``coordinator_restart`` (the coordinator stopped dead, and ``duration_s`` later a new one attaches to the run
folder as ``bt-exec fleet --attach`` does).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

import yaml

from executive.campaign.fleet_world import FLEET_FAULTS, FleetFault, FleetWorld
from executive.campaign.stepped import STEP_S
from executive.campaign.stepped_vehicle import SteppedVehicle
from executive.fleet import executives as ex_mod
from executive.fleet import runtime
from executive.fleet.scheduler import Actor, Scheduler
from executive.schema import clock as clock_mod
from executive.schema.clock import SteppedClock
from executive.tree import flight_log

log = logging.getLogger("bt_exec.fleet")

TIME_LIMIT_S = 3600.0
SETTLE_S = 120.0  # after the limit: how long the flights have to stop before they are ended dead
SEED_SPAN = 1000  # a vehicle's simulator seed: the world's, its number and the vehicle's place


def fly_fleet(world: FleetWorld, folder: Path, limit_s: float = TIME_LIMIT_S) -> dict[str, Any]:
    """Fly ``world`` into ``folder`` on the stepped clock; the fleet summary (also ``folder/summary.json``)."""
    return SteppedFleet.for_world(world, folder, limit_s).fly()


class SteppedFleet:
    """One fleet mission: its vehicles, its coordinator(s) and its faults on one scheduler."""

    def __init__(self, fleet: Any, folder: Path, world: FleetWorld, limit_s: float) -> None:
        self.fleet, self.folder, self.world, self.limit_s = fleet, folder, world, limit_s
        self.clock = SteppedClock()
        self.scheduler = Scheduler(self.clock, STEP_S)
        self.vehicles: dict[str, SteppedVehicle] = {}
        self.coordinators: list[Any] = []
        self.coordinator_actors: list[Actor] = []
        self.faults = sorted(world.fleet_faults, key=lambda f: f.at_s)
        self.scheduler.saves_read_midway = self._restart_pending()  # else only the end's files are read
        self.summary: dict[str, Any] | None = None
        self.homes: dict[str, tuple[float, float, float]] = {}
        self.ended_dead = False

    @classmethod
    def for_world(cls, world: FleetWorld, folder: Path, limit_s: float = TIME_LIMIT_S) -> SteppedFleet:
        """``world``'s fleet file written into ``folder`` and loaded (raises Problems, file:line)."""
        from executive.fleet.file import load_fleet
        from executive.sim.faults import parse_fault
        for name, faults in world.sim_faults.items():
            for fault in faults:
                try:
                    parse_fault(fault)
                except ValueError as exc:
                    raise ValueError(f"vehicle {name}: simulator fault {fault!r}: {exc}") from None
        for f in world.fleet_faults:
            if f.kind not in FLEET_FAULTS:
                raise ValueError(f"fleet fault {f.kind!r}: expected one of {', '.join(FLEET_FAULTS)}")
        folder.mkdir(parents=True, exist_ok=True)
        return cls(load_fleet(world.write(folder)), folder, world, limit_s)

    # -- the flight ---------------------------------------------------------------
    def fly(self) -> dict[str, Any]:
        machine = clock_mod.use(self.clock)
        runtime_before = runtime.use(self.scheduler)
        record_factory = logging.getLogRecordFactory()
        logging.setLogRecordFactory(_stamped(record_factory))
        in_hand_before = flight_log.flight_in_hand
        flight_log.flight_in_hand = lambda: self.scheduler.owner
        root = logging.getLogger()
        handlers, level = list(root.handlers), root.level
        root.setLevel(logging.INFO)
        logging.getLogger("pymavlink").setLevel(logging.WARNING)
        try:
            self._homes()
            self.scheduler.on_step.append(self._step)
            self._spawn_coordinator(attach=False)
            self.scheduler.run(self._finished)
        finally:
            self.scheduler.close()
            for v in self.vehicles.values():
                v.close()
                ex_mod.in_process.pop(v.api.url, None)
            root.handlers[:] = handlers
            root.setLevel(level)
            flight_log.flight_in_hand = in_hand_before
            logging.setLogRecordFactory(record_factory)
            runtime.use(runtime_before)
            clock_mod.use(machine)
        failed = next((a.error for a in self.coordinator_actors if a.error is not None), None)
        if failed is not None:
            raise RuntimeError(f"the fleet's coordinator raised: {failed!r}") from failed
        summary = self.summary or {"exit_code": 1, "result": "incomplete", "reason": "the coordinator never ended"}
        summary["stepped"] = self.figures()
        (self.folder / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
        return summary

    def cpu_s(self) -> dict[str, float]:
        """CPU seconds by part, once flown: the coordinator(s) with their polls and jobs, the flights; the rest
        (the simulators, the links' pumps, the scheduler) is the process's less these (a bench's figures, counted
        only with ``scheduler.counts_cpu`` set before the flight)."""
        if not self.scheduler.counts_cpu:
            raise RuntimeError("the actors' CPU was not counted: set scheduler.counts_cpu before the flight")
        coordinator = sum(a.cpu_s for a in self.scheduler.actors if a.owner is None)
        flights = sum(a.cpu_s for a in self.scheduler.actors if a.owner is not None)
        return {"coordinator": round(coordinator, 2), "flights": round(flights, 2)}

    def figures(self) -> dict[str, Any]:
        """What the stepped run itself says: its simulated time and each vehicle's API calls."""
        return {"simulated_s": round(self.clock.now, 3), "ended_dead": self.ended_dead,
                "api_calls": {name: dict(sorted(v.api.calls.items())) for name, v in self.vehicles.items()}}

    def _homes(self) -> None:
        from executive.fleet.simulated import simulated_homes
        from executive.sim.vehicle_model import Config
        vehicles = list(self.fleet.vehicles)
        first = vehicles[0].home or (Config.home_lat, Config.home_lon, Config.home_alt_msl)
        drawn = simulated_homes(len(vehicles), (first[0], first[1], first[2]), self.fleet.mission.geofence)
        for v, home in zip(vehicles, drawn):
            self.homes[v.name] = tuple(v.home) if v.home is not None else home

    def _finished(self) -> bool:
        if self.ended_dead or any(a.error is not None for a in self.coordinator_actors):
            return True
        # A restart comes after the release: a fleet never released (not flown, cancelled) has none to wait for.
        coordinators_done = bool(self.coordinator_actors) and all(a.finished for a in self.coordinator_actors) \
            and not (self._restart_pending() and self._released() is not None)
        if not coordinators_done:
            return False
        return all(v.done() for v in self.vehicles.values())

    def _restart_pending(self) -> bool:
        return any(f.kind == "coordinator_restart" for f in self.faults)

    # -- each step ------------------------------------------------------------------
    def _step(self) -> None:
        now = self.clock.now
        for v in self.vehicles.values():
            if not v.at_rest():
                self.scheduler.stepping(v.actor, v.step, STEP_S)
        released = self._released()
        while self.faults and released is not None and now >= released + self.faults[0].at_s:
            self._fault(self.faults.pop(0))
        if now >= self.limit_s:
            # Past the limit the fleet may be ended dead, its coordinator with it, before its last save: its saves
            # once a second are the run folder's from here on, as they would be on the disk.
            self.scheduler.saves_read_midway = True
            for v in self.vehicles.values():
                v.limit(self.limit_s)
        if now >= self.limit_s + SETTLE_S and not self.ended_dead:
            self.ended_dead = True
            log.warning("the fleet did not end within %g s of simulated time: ended dead", self.limit_s + SETTLE_S)
            self.scheduler.close()
            for v in self.vehicles.values():
                v.grounded_or_dead = True

    def _released(self) -> float | None:
        for c in self.coordinators:
            if c.released_at is not None:
                return float(c.released_at - self.clock.epoch)
        return None

    def _fault(self, fault: FleetFault) -> None:
        log.warning("fleet fault %s%s at %.2f s", fault.kind, f" of {fault.vehicle}" if fault.vehicle else "",
                    self.clock.now)
        if fault.kind == "coordinator_restart":
            for actor in self.scheduler.actors:
                if actor.owner is None and not actor.finished:
                    self.scheduler.kill(actor)
            for c in self.coordinators:
                c.log.close()
            self.scheduler.flush()  # what it had saved is on the disk for the one that attaches
            self.summary = None
            self.coordinator_actors = [self.scheduler.spawn("coordinator, attaching", self._attach_later(
                fault.duration_s))]
            return
        v = self.vehicles.get(fault.vehicle or "")
        if v is None and any(w.name == fault.vehicle for w in self.fleet.vehicles):
            # The allocation gave it no work, so no executive was started: nothing to kill or silence, as the
            # process target finds no pid (seed 7, mission 17 raised here).
            log.warning("fleet fault %s of %s: it has no executive (no work was given it)", fault.kind, fault.vehicle)
            return
        if v is None:
            raise ValueError(f"fleet fault {fault.kind}: no vehicle {fault.vehicle!r} in the fleet")
        if fault.kind == "executive_killed":
            v.kill(self.scheduler)
        elif fault.kind == "api_silent":
            v.api.silent_until = self.clock.now + fault.duration_s
        else:
            raise ValueError(f"fleet fault {fault.kind!r}: expected executive_killed, api_silent or "
                             f"coordinator_restart")

    # -- the coordinator ------------------------------------------------------------
    def _spawn_coordinator(self, attach: bool) -> None:
        self.coordinator_actors.append(self.scheduler.spawn("coordinator", lambda: self._coordinate(attach)))

    def _attach_later(self, after_s: float) -> Any:
        def attach() -> None:
            runtime.sleep(after_s)
            self._coordinate(True)
        return attach

    def _coordinate(self, attach: bool) -> None:
        from executive.fleet.coordinator import READY_SLACK_S, Coordinator
        from executive.fleet.summary import fleet_summary
        c = Coordinator(self.fleet, self.folder)
        self.coordinators.append(c)
        if attach:
            c.restore()
        else:
            pois = list(self.fleet.work.load().pois)
            allocation = c.allocate_work(pois, {k: (h[0], h[1]) for k, h in self.homes.items()})
            if allocation.uncovered:
                c.log.write("refused", f"{len(allocation.uncovered)} PoIs no vehicle can fly: nothing flown",
                            uncovered=[list(u) for u in allocation.uncovered])
                self._end(c, {**fleet_summary(c), "exit_code": 2, "result": "not flown"})
                return
            c.launch(self._launcher)
            lost = c.wait_ready(self.fleet.mission.connection.connect_timeout_s + READY_SLACK_S)
            if lost:
                for v in self.vehicles.values():
                    v.request_stop("the fleet was cancelled: not every vehicle could be reached")
                c.cancel()
                self._end(c, {**fleet_summary(c), "exit_code": 2, "result": "cancelled"})
                return
            c.release()
        c.fly()
        self._end(c, fleet_summary(c))

    def _end(self, c: Any, summary: dict[str, Any]) -> None:
        c.log.write("summary", f"exit {summary['exit_code']}", summary=summary)
        self.summary = summary
        c.close()

    def _launcher(self, v: Any, route: list[int]) -> ex_mod.Executive | None:
        if v.api is not None:
            raise ValueError(f"vehicle {v.name}: an api: vehicle is an executive of its own, not flown stepped")
        pois = self.coordinators[0].pois
        doc = self.fleet.mission_document(v, [pois[i] for i in route])
        k = list(self.fleet.vehicles).index(v)
        vehicle = SteppedVehicle(v.name, self.folder, self.scheduler, self._sim_args(v, k))
        doc["tree"] = ex_mod.gated_tree(Path(doc["tree"]), self.folder / f"{v.name}.tree.yaml").name  # beside it
        mission = self.folder / f"{v.name}.mission.yaml"
        mission.write_text(yaml.safe_dump(doc, sort_keys=False))
        self.vehicles[v.name] = vehicle
        ex_mod.in_process[vehicle.api.url] = vehicle.api
        vehicle.start(mission, self.limit_s)
        return ex_mod.Executive(v.name, vehicle.api.url, None, mission=str(mission), out=str(vehicle.out),
                                err=str(vehicle.err), log=str(vehicle.log), tlog=str(vehicle.tlog), started=True)

    def _sim_args(self, v: Any, k: int) -> list[str]:
        lat, lon, alt = self.homes[v.name]
        personality = self.world.personalities.get(v.name) or ("px4" if v.autopilot.value == "px4" else "ardupilot")
        seed = (self.world.campaign_seed * SEED_SPAN + self.world.number) * SEED_SPAN + k
        args = ["--autopilot", personality, "--sysid", str(v.sysid or k + 1), f"--home={lat:.7f},{lon:.7f},{alt:g}",
                "--seed", str(seed)]
        for f in self.world.sim_faults.get(v.name, ()):
            args += ["--fault", f]
        return args


def _stamped(factory: Any) -> Any:
    def make(*args: Any, **kwargs: Any) -> logging.LogRecord:
        record: logging.LogRecord = factory(*args, **kwargs)
        record.created = clock_mod.wall()
        record.msecs = (record.created % 1) * 1000
        return record
    return make
