"""A fleet campaign's mission against real autopilots: one SITL per vehicle (ArduCopter ``-I N`` with its own
``SYSID_THISMAV``, PX4 by an instance of its own), the coordinator and its executives as processes, as
``bt-exec fleet FLEET.yaml`` runs them, on the machine's clock with the SITLs' speed-up.

:func:`fly_fleet` flies a :class:`~executive.campaign.fleet_world.FleetWorld` into a run folder: the coordinator's
files and every vehicle's (``bt-exec fleet``'s own), and beside them ``fleet.yaml`` and ``world.json`` (the world,
as it writes itself), ``fleet-sitl.yaml`` (the fleet file flown: each vehicle's connection, system id and home its
SITL's), ``NAME.autopilot.tlog`` (what each ArduCopter said on its SERIAL2, its executive alive or not,
executive.sitl.witness), ``sitl/vehicle-K/`` (each SITL's working folder and console
log), ``coordinator.out`` / ``coordinator.err.log`` (each coordinator's output, one more per attach) and
``sitl-faults.jsonl`` (each fault caused and when, each fault skipped and why, and each autopilot's own last word:
armed or not, at the end).
"""

from __future__ import annotations

import contextlib
import copy
import json
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from executive.campaign.fleet_world import FleetFault, FleetWorld
from executive.campaign.sitl_fleet_faults import (
    LINK_KINDS,
    Px4Faults,
    ReleaseTime,
    Skipped,
    fleet_fault_json,
    signal_executive,
    split_faults,
)
from executive.fleet.executives import RECORD
from executive.sitl.faults import FaultRelay, GroundStationFaults, UdpFaultRelay
from executive.sitl.fleet import SitlVehicle, start_fleet, stop_fleet
from executive.sitl.witness import Witness

ARDUCOPTER_SPEEDUP = 10
MIXED_SPEEDUP = 5  # PX4 dropped mission uploads at 10 beside other SITLs on two cores (tests/sitl/test_fleet_flights)
READY_TIMEOUT_S = 120  # the executives' start-up on a loaded machine (bt-exec fleet --ready-timeout)
START_SLACK_S = READY_TIMEOUT_S + 60  # the wall seconds before the release: SITLs, allocation, executives
FAULTS_LOG = "sitl-faults.jsonl"
SITL_FLEET = "fleet-sitl.yaml"
WARM_UP_S = 60  # wall seconds for an ArduCopter's EKF to use its GPS before the fleet starts
LANDING_WAIT_S = 60  # at the end: wall seconds for the autopilots still armed (an executive killed) to land
# SITL's quad, not the mission's aircraft (executive.campaign.sitl_target): 9 minutes on its 3300 mAh.
ARDUCOPTER_ENDURANCE_MIN = 9.0


@dataclass(frozen=True)
class SitlFleetTarget:
    """Fleet missions against SITL: ArduCopter from ``arducopter_folder``, PX4 from ``px4_folder`` (None: the
    harness's defaults), at ``speedup`` (None: 10 with ArduCopters only, 5 with a PX4 among them)."""

    arducopter_folder: str | None = None
    px4_folder: str | None = None
    speedup: float | None = None
    name = "ardupilot-sitl"

    def speedup_for(self, world: FleetWorld) -> float:
        if self.speedup is not None:
            return self.speedup
        return MIXED_SPEEDUP if "px4" in world.personalities.values() else ARDUCOPTER_SPEEDUP

    def fly_fleet(self, world: FleetWorld, folder: Path, limit_s: float) -> dict[str, Any]:
        """Fly ``world`` into ``folder``; the fleet summary (``summary.json``). ``limit_s``: the simulated seconds
        the fleet may fly from its release; past them (in wall seconds: ``limit_s`` / the speed-up) the
        coordinator and the executives are stopped and the summary says the mission did not end."""
        return _Flight(self, for_sitl(world), folder, limit_s).fly()


def for_sitl(world: FleetWorld) -> FleetWorld:
    """``world`` with each ArduCopter's pack SITL's quad's (``endurance_min`` 9, where the mission's tree takes
    it): the allocation, the vehicles' own checks and the rules then plan with the pack that flies. Flying the
    survey, SITL's quad used 6.0 mAh a second of its 3300 (executive.campaign.sitl_target); a world drawn for the
    mission's 15 minutes ran its packs down to battery_low on SITL."""
    declared = _tree_parameters(Path(str(world.fleet_document["mission"])))
    if "endurance_min" not in declared:
        return world
    doc = copy.deepcopy(world.fleet_document)
    for v in doc["vehicles"]:
        if world.personalities.get(str(v["name"]), "ardupilot") != "px4":
            v["parameters"] = {**(v.get("parameters") or {}), "endurance_min": ARDUCOPTER_ENDURANCE_MIN}
    return replace(world, fleet_document=doc)


def fly_fleet(world: FleetWorld, folder: Path, limit_s: float) -> dict[str, Any]:
    """:meth:`SitlFleetTarget.fly_fleet` with the harness's SITLs and speed-ups."""
    return SitlFleetTarget().fly_fleet(world, folder, limit_s)


class _Flight:
    def __init__(self, target: SitlFleetTarget, world: FleetWorld, folder: Path, limit_s: float) -> None:
        self.target, self.world, self.folder, self.limit_s = target, world, folder, limit_s
        self.speedup = target.speedup_for(world)
        self.names = [str(v["name"]) for v in world.fleet_document["vehicles"]]
        self.events: list[dict[str, Any]] = []
        self.coordinators: list[subprocess.Popen[bytes]] = []
        self.released: float | None = None  # time.monotonic()
        self.clocks: list[ReleaseTime | Px4Faults] = []  # told of the release
        self.fleet_clocks: dict[str, ReleaseTime] = {}  # each ArduCopter's seconds from the release
        self.later: list[tuple[float, Callable[[], None]]] = []  # (time.monotonic(), what): an API back

    def note(self, event: str, **fields: Any) -> None:
        since = None if self.released is None else round((time.monotonic() - self.released) * self.speedup, 2)
        self.events.append({"event": event, "fleet_s": since, **fields})

    # -- the whole mission ---------------------------------------------------------
    def fly(self) -> dict[str, Any]:
        self.folder.mkdir(parents=True, exist_ok=True)
        kinds = ["px4" if self.world.personalities.get(n) == "px4" else "arducopter" for n in self.names]
        homes = [tuple(float(x) for x in v["home"]) for v in self.world.fleet_document["vehicles"]]
        started = time.monotonic()
        vehicles = start_fleet(self.folder / "sitl", kinds, homes[0], self.speedup,  # type: ignore[arg-type]
                               arducopter_folder=_path(self.target.arducopter_folder),
                               px4_folder=_path(self.target.px4_folder), homes=homes)  # type: ignore[arg-type]
        faults: list[Any] = []
        urls: list[str] = []
        witnesses: dict[str, Witness] = {}
        release_s = world_release_s(self.world)
        try:
            with ThreadPoolExecutor(max_workers=len(vehicles)) as pool:
                ready = list(pool.map(lambda v: warm_up(v, WARM_UP_S), vehicles))
            self.note("sitl_started", wall_s=round(time.monotonic() - started, 1), gps_used=ready,
                      vehicles=[{"name": n, "kind": v.kind, "sysid": v.sysid, "url": v.url,
                                 "instance": v.instance} for n, v in zip(self.names, vehicles)])
            for name, v in zip(self.names, vehicles):
                taken, skipped = split_faults(self.world.personalities.get(name, "ardupilot"),
                                              self.world.sim_faults.get(name, []), name)
                self.events += [s.as_json() for s in skipped]
                url = v.url
                if v.kind == "px4":
                    link = [f for f in taken if f.kind in LINK_KINDS]
                    if link:  # on PX4's own clock, from its stream through the relay
                        clock = ReleaseTime(self.speedup, release_s)
                        self.clocks.append(clock)
                        udp = UdpFaultRelay(v.api_in_port, clock, link, self.world.number)  # type: ignore[union-attr]
                        faults.append((name, udp))
                        url = udp.url
                    if len(link) < len(taken):
                        px4 = Px4Faults(v.gcs_url, [f for f in taken if f not in link], self.speedup, release_s)
                        self.clocks.append(px4)
                        faults.append((name, px4))
                else:
                    base = v.base  # type: ignore[union-attr]
                    # The fleet's faults on this vehicle are timed by its own clock: a loaded machine slows SITL
                    # below its speed-up, and the world's seconds are the vehicle's.
                    own = self.fleet_clocks[name] = ReleaseTime(self.speedup, 0.0)
                    self.clocks.append(own)
                    witnesses[name] = Witness(f"tcp:127.0.0.1:{base + 3}", self.folder / f"{name}.autopilot.tlog",
                                              own)
                    if taken:
                        clock = ReleaseTime(self.speedup, release_s)
                        self.clocks.append(clock)
                        if any(f.kind in LINK_KINDS for f in taken):
                            relay = FaultRelay(base, clock, taken, self.world.number)
                            faults.append((name, relay))
                            url = relay.url
                        faults.append((name, GroundStationFaults(v.gcs_url, clock, taken)))
                urls.append(url)
            path = self.write_fleet(vehicles, urls)
            summary = self.run_coordinators(path)
        finally:
            self.stop_executives()
            until = time.monotonic() + LANDING_WAIT_S
            for w in witnesses.values():
                w.wait_disarmed(until)
            # A PX4 behind a relay sends only to the relay (its first sender): its last words come through it.
            through = {name: f.url for name, f in faults if isinstance(f, UdpFaultRelay)}
            for name, f in faults:
                if not isinstance(f, UdpFaultRelay):
                    self._closed(name, f)
            others = [(n, v) for n, v in zip(self.names, vehicles) if n not in witnesses]
            words = {w["name"]: w for w in _last_words([n for n, _ in others], [v for _, v in others],
                                                       max(0.0, until - time.monotonic()), through)}
            for name, f in faults:
                if isinstance(f, UdpFaultRelay):
                    self._closed(name, f)
            for name, w in witnesses.items():
                w.close()
                words[name] = {"name": name, **w.record(self.released, self.speedup)}
            self.note("autopilots_at_end", vehicles=[words[n] for n in self.names])
            stop_fleet(vehicles)
            with open(self.folder / FAULTS_LOG, "w") as out:
                for e in self.events:
                    out.write(json.dumps(e, default=str) + "\n")
        return summary

    def _closed(self, name: str, f: Any) -> None:
        f.close()
        for e in getattr(f, "events", []):
            self.events.append({**e, "vehicle": name})
        if isinstance(f, (FaultRelay, UdpFaultRelay)):
            self.events.append({"event": "relay", "vehicle": name, **f.counts})

    def write_fleet(self, vehicles: list[SitlVehicle], urls: list[str]) -> Path:
        """The world's fleet file (as the world writes it, with its work's files) with each vehicle's connection,
        system id, autopilot and home its SITL's."""
        doc = yaml.safe_load(self.world.write(self.folder).read_text())
        for v, sitl, url in zip(doc["vehicles"], vehicles, urls):
            for key in ("api", "token_file", "ca", "fingerprint"):
                v.pop(key, None)
            v.update(connection=url, sysid=sitl.sysid, autopilot="px4" if sitl.kind == "px4" else "ardupilot",
                     home=list(sitl.home))
        path = self.folder / SITL_FLEET
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        return path

    # -- the coordinators and the fleet's faults -----------------------------------------
    def start_coordinator(self, path: Path, attach: bool) -> subprocess.Popen[bytes]:
        n = len(self.coordinators)
        suffix = "" if n == 0 else f".{n + 1}"
        command = [sys.executable, "-m", "executive.cli", "fleet", str(path), "--json"]
        command += ["--attach", str(self.folder)] if attach else ["--out", str(self.folder), "--ready-timeout",
                                                                  str(READY_TIMEOUT_S)]
        with open(self.folder / f"coordinator{suffix}.out", "wb") as out, \
                open(self.folder / f"coordinator{suffix}.err.log", "wb") as err:
            proc = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=out, stderr=err,
                                    cwd=self.folder, start_new_session=True)
        self.coordinators.append(proc)
        return proc

    def run_coordinators(self, path: Path) -> dict[str, Any]:
        proc = self.start_coordinator(path, attach=False)
        pending = sorted(self.world.fleet_faults, key=lambda f: f.at_s)
        deadline = time.monotonic() + START_SLACK_S
        restart_at: float | None = None
        while True:
            now = time.monotonic()
            if self.released is None and _released(self.folder):
                self.released = now
                deadline = now + self.limit_s / self.speedup
                for clock in self.clocks:
                    clock.release()
                self.note("release")
            if self.released is not None:
                for fault in [f for f in pending if self.fleet_s(f.vehicle, now) >= f.at_s]:
                    pending.remove(fault)
                    restart_at = self.cause(fault, proc, now) or restart_at
            for due, action in [x for x in self.later if now >= x[0]]:
                self.later.remove((due, action))
                action()
            if restart_at is not None and now >= restart_at:
                restart_at = None
                proc = self.start_coordinator(path, attach=True)
                self.note("coordinator_attached")
            elif restart_at is None and proc.poll() is not None:
                break
            if now > deadline:
                self.note("time_limit", limit_s=self.limit_s, released=self.released is not None)
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
                proc.wait()
                break
            time.sleep(0.1)
        for _, action in self.later:
            action()
        for fault in pending:
            self.events.append({"event": "not_caused", **fleet_fault_json(fault),
                                "why": "the fleet had ended (or never been released) by then"})
        return self.summary(proc)

    def fleet_s(self, vehicle: str | None, now: float) -> float:
        """The world's seconds from the release: the vehicle's own (its autopilot's clock), else the first
        ArduCopter's, else the machine's times the speed-up."""
        assert self.released is not None
        clock = self.fleet_clocks.get(vehicle or "") or next(iter(self.fleet_clocks.values()), None)
        t = clock.now() if clock is not None else None
        return t if t is not None else (now - self.released) * self.speedup

    def cause(self, fault: FleetFault, proc: subprocess.Popen[bytes], now: float) -> float | None:
        """Cause ``fault``; for a coordinator's restart, when the new one is to attach (monotonic)."""
        fields = fleet_fault_json(fault)
        if fault.kind == "coordinator_restart":
            if proc.poll() is not None:
                self.note("not_caused", **fields, why="the coordinator had ended")
                return None
            proc.kill()  # SIGKILL: stopped dead, as kill -9
            proc.wait()
            self.note("coordinator_killed", **fields, pid=proc.pid)
            # A coordinator's seconds: the same seconds lost_after_s counts, on the machine's clock.
            return now + fault.duration_s
        pid = _executive_pid(self.folder, fault.vehicle)
        if fault.kind == "executive_killed":
            problem = signal_executive(pid, signal.SIGKILL)
            self.note("executive_killed" if problem is None else "not_caused", **fields, pid=pid, why=problem)
        elif fault.kind == "api_silent":
            # Its process stopped (SIGSTOP) and continued: the API is silent, and so are its ticks and link
            # (the autopilot flies its uploaded mission alone), unlike the stepped clock's, whose executive
            # flies on. The silence is the coordinator's seconds, those lost_after_s counts.
            problem = signal_executive(pid, signal.SIGSTOP)
            self.note("api_silent" if problem is None else "not_caused", **fields, pid=pid, why=problem)
            if problem is None:
                self.later.append((now + fault.duration_s, lambda: self.api_back(fault.vehicle, pid)))
        else:
            self.events.append(Skipped(fault.vehicle, fault.kind, "not a fleet fault SITL knows").as_json())
        return None

    def api_back(self, vehicle: str | None, pid: int | None) -> None:
        signal_executive(pid, signal.SIGCONT)
        self.note("api_back", vehicle=vehicle, pid=pid)

    def summary(self, proc: subprocess.Popen[bytes]) -> dict[str, Any]:
        try:
            found: dict[str, Any] = json.loads((self.folder / "summary.json").read_text())
            return found
        except (OSError, ValueError):
            pass
        why = "the time limit" if any(e["event"] == "time_limit" for e in self.events) else \
            f"the coordinator ended (exit {proc.returncode}) without a summary"
        return {"fleet": self.world.fleet_document.get("name"), "exit_code": proc.returncode, "result": "not ended",
                "reason": why, "folder": str(self.folder)}

    def stop_executives(self) -> None:
        """Every executive of the run still going (the time limit, or a coordinator that ended first): SIGCONT
        (one may be stopped) and SIGTERM, then SIGKILL."""
        for p in self.coordinators:
            if p.poll() is None:
                p.kill()
                p.wait()
        pids = [pid for name in self.names for pid in [_executive_pid(self.folder, name)] if pid is not None]
        for pid in pids:
            signal_executive(pid, signal.SIGCONT)
        alive = [pid for pid in pids if signal_executive(pid, signal.SIGTERM) is None]
        end = time.monotonic() + 10
        while alive and time.monotonic() < end:
            alive = [pid for pid in alive if _running(pid)]
            time.sleep(0.2)
        for pid in alive:
            signal_executive(pid, signal.SIGKILL)


def warm_up(v: SitlVehicle, timeout_s: float) -> bool:
    """An ArduCopter brought to where the simulator's vehicles start: its EKF using GPS, by a client on SERIAL0
    that then leaves it to the executive. ArduCopter SITL runs its clock only once a client is on SERIAL0, and
    takes AUTO only once its EKF uses GPS, about 40 s of its time later (the simulator: a fix 2 s after the first
    message), so without this a world's fault at 40 s from the release would find it still on the ground
    waiting. Whether the EKF said so in time (a PX4 SIH is ready in 4 s of its time: not waited for)."""
    if v.kind != "arducopter":
        return True
    from executive.mavlink.mavutil_v2 import mavutil
    conn = mavutil.mavlink_connection(v.url, source_system=254, source_component=190)
    try:
        end = time.monotonic() + timeout_s
        beat = 0.0
        while time.monotonic() < end:
            if time.monotonic() >= beat:
                beat = time.monotonic() + 1.0
                conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            m = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
            if m is not None and "is using GPS" in m.text:
                return True
        return False
    finally:
        conn.close()


def world_release_s(world: FleetWorld) -> float:
    """When the world's fleet is released, in its vehicles' simulator seconds: the last one's fix, and a few
    seconds (executive.campaign.fleet_world)."""
    from executive.campaign.fleet_world import RELEASE_SLACK_S
    from executive.campaign.schedule import READY_S
    return max(READY_S.get(p, READY_S["ardupilot"]) for p in world.personalities.values()) + RELEASE_SLACK_S


def _path(text: str | None) -> Path | None:
    return Path(text) if text else None


def _released(folder: Path) -> bool:
    try:
        text = (folder / "coordinator.jsonl").read_text()
    except OSError:
        return False
    return '"kind": "release"' in text or '"kind":"release"' in text


def _executive_pid(folder: Path, name: str | None) -> int | None:
    try:
        record = json.loads((folder / RECORD).read_text())
    except (OSError, ValueError):
        return None
    for e in record.get("executives", ()):
        if e.get("name") == name and e.get("started"):
            pid = e.get("pid")
            return int(pid) if pid is not None else None
    return None


def _running(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _tree_parameters(mission: Path) -> set[str]:
    """The parameters the base mission's tree declares (a vehicle parameter it does not is refused)."""
    try:
        doc = yaml.safe_load(mission.read_text()) or {}
        tree = yaml.safe_load((mission.parent / str(doc["tree"])).read_text()) or {}
    except (OSError, KeyError, yaml.YAMLError):
        return set()
    return set(tree.get("parameters") or {})


def _last_words(names: list[str], vehicles: list[SitlVehicle], wait_s: float,
                through: dict[str, str] | None = None) -> list[dict[str, Any]]:
    """Each PX4's own state at the end, from its HEARTBEAT on its API link once its executive has gone: armed,
    and its mode; one still armed (its executive killed, its uploaded mission flying on) is waited for within
    ``wait_s`` in all. ``through``: a vehicle's relay (``udpout:``), told of this listener by a HEARTBEAT of its
    own. (Each ArduCopter's is its witness's, on SERIAL2, executive.sitl.witness.)"""
    from executive.mavlink.mavutil_v2 import mavutil
    out = []
    until = time.monotonic() + wait_s
    for name, v in zip(names, vehicles):
        url = (through or {}).get(name, v.url)
        word: dict[str, Any] = {"name": name}
        try:
            conn = mavutil.mavlink_connection(url, source_system=254, source_component=190)
        except OSError as exc:
            out.append({**word, "problem": str(exc)})
            continue
        try:
            first = time.monotonic()
            end = max(until, first + 5)
            while time.monotonic() < end:
                if url.startswith("udpout:"):
                    conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                                            0, 0, 0)
                m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
                if m is None or m.get_srcComponent() != 1 or m.autopilot == mavutil.mavlink.MAV_AUTOPILOT_INVALID:
                    continue
                word.update(armed=bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED),
                            mode=mavutil.mode_string_v10(m), waited_s=round(time.monotonic() - first, 1))
                if not word["armed"]:
                    break
            if "armed" not in word:
                word["problem"] = "no HEARTBEAT"
        finally:
            conn.close()
        out.append(word)
    return out
