"""A fleet mission's run folder read back for its rules (executive.campaign.fleet_invariants): the coordinator's
log, state and summary, and each vehicle's tlog (its positions on the tlog's own clock, which every vehicle of a
fleet mission shares: the machine's, or the stepped clock), flight log and run summary.

Times here are the tlogs' and the coordinator log's own (seconds since the epoch); a run folder's coordinator and
executives write them from one clock.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from executive.campaign.fleet_world import FleetWorld
from executive.campaign.logs import Tlog, every_position, read_tlog
from executive.campaign.track import Track, track_of
from executive.mavlink.mavutil_v2 import mavutil

mavlink = mavutil.mavlink
WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
# ArduCopter's and PX4's modes of a way home (mavutil.mode_string_v10's names).
HOMEWARD_MODES = {"RTL", "SMART_RTL", "LAND", "AUTO.RTL", "AUTO.LAND"}


@dataclass(frozen=True)
class Fix:
    """One GLOBAL_POSITION_INT of a vehicle's autopilot."""

    t: float  # seconds since the epoch, the tlog's stamp
    lat: float
    lon: float
    alt_m: float  # above mean sea level
    rel_m: float  # above its home


@dataclass
class Upload:
    """A mission the executive uploaded (mission_type 0): when its MISSION_COUNT went, and its waypoints."""

    t: float
    waypoints: dict[int, tuple[float, float]] = field(default_factory=dict)  # seq -> (lat, lon) of NAV_WAYPOINTs
    alts: dict[int, float] = field(default_factory=dict)  # seq -> its altitude (z: above home, frame 3)


@dataclass
class VehicleLogs:
    name: str
    tlog: Tlog
    track: Track
    fixes: list[Fix]
    uploads: list[Upload]
    reached: list[tuple[float, int]]  # (time, seq) of each MISSION_ITEM_REACHED
    currents: list[tuple[float, int]]  # (time, seq) of each MISSION_CURRENT whose seq changed
    battery: list[tuple[float, float]]  # (time, %) of each SYS_STATUS battery_remaining
    out: dict[str, Any] | None  # its run's --json summary (NAME.out.json), None when it has none
    parameters: dict[str, Any]  # its mission file's
    # (start, end) of each stretch its autopilot flew in a return or landing mode (its HEARTBEATs): on its way
    # home, not flying its work.
    homeward: list[tuple[float, float]] = field(default_factory=list)

    @property
    def takeover_at(self) -> float | None:
        """When a pilot or the autopilot's own failsafe took the vehicle (a mode change nobody asked for)."""
        return None if self.track.takeover is None else self.tlog.start + self.track.takeover[0]

    def fix_at(self, t: float) -> Fix | None:
        before = [f for f in self.fixes if f.t <= t]
        return before[-1] if before else None

    def charge_at(self, t: float) -> float | None:
        before = [pct for at, pct in self.battery if at <= t]
        return before[-1] if before else None


@dataclass
class RunFolder:
    folder: Path
    world: FleetWorld
    events: list[dict[str, Any]]  # coordinator.jsonl (every coordinator's, in order)
    state: dict[str, Any]  # coordinator.json
    summary: dict[str, Any]  # summary.json ({} when none was written)
    pois: list[tuple[float, float]]  # the coordinator's PoIs (a survey's grid too)
    vehicles: dict[str, VehicleLogs]
    poi_alts: list[float | None] = field(default_factory=list)  # each PoI's own altitude above home, if it has one

    @property
    def speedup(self) -> float:
        return float(self.state.get("speedup") or 1.0)

    def released_at(self) -> float | None:
        return next((float(e["time"]) for e in self.events if e.get("kind") == "release"), None)

    def of_kind(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e.get("kind") == kind]


def read_fixes(path: Path) -> list[Fix]:
    """Every GLOBAL_POSITION_INT of the autopilot in a tlog (pymavlink's indexed reader: only those decoded)."""
    try:
        if path.stat().st_size == 0:
            return []
    except OSError:
        return []
    conn = mavutil.mavmmaplog(str(path))
    try:
        return fixes_of(every_position(conn, path.read_bytes()))
    finally:
        conn.close()


def fixes_of(positions: list[Any]) -> list[Fix]:
    """The GLOBAL_POSITION_INTs that hold a position, as Fixes."""
    return [Fix(float(m._timestamp), m.lat / 1e7, m.lon / 1e7, m.alt / 1000.0, m.relative_alt / 1000.0)
            for m in positions if not (m.lat == 0 and m.lon == 0)]  # (0, 0): no position yet


def read_vehicle(folder: Path, name: str) -> VehicleLogs:
    tlog = read_tlog(folder / f"{name}.tlog", positions=True)
    uploads: list[Upload] = []
    reached: list[tuple[float, int]] = []
    battery: list[tuple[float, float]] = []
    currents: list[tuple[float, int]] = []
    homeward: list[tuple[float, float]] = []
    home_since: float | None = None
    for p in tlog.packets:
        kind = p.msg.get_type()
        t = tlog.start + p.t
        if not p.out and kind == "HEARTBEAT" and p.msg.get_srcComponent() == 1:
            going_home = mavutil.mode_string_v10(p.msg) in HOMEWARD_MODES
            if going_home and home_since is None:
                home_since = t
            elif not going_home and home_since is not None:
                homeward.append((home_since, t))
                home_since = None
        if p.out and kind == "MISSION_COUNT" and p.msg.mission_type == 0:
            uploads.append(Upload(t))
        elif p.out and kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and p.msg.mission_type == 0 and uploads:
            if p.msg.command == WAYPOINT and p.msg.seq > 0:
                scale = 1e7 if kind == "MISSION_ITEM_INT" else 1.0
                uploads[-1].waypoints[p.msg.seq] = (p.msg.x / scale, p.msg.y / scale)
                uploads[-1].alts[p.msg.seq] = float(p.msg.z)
        elif not p.out and kind == "MISSION_ITEM_REACHED":
            reached.append((t, int(p.msg.seq)))
        elif not p.out and kind == "MISSION_CURRENT" and (not currents or currents[-1][1] != p.msg.seq):
            currents.append((t, int(p.msg.seq)))
        elif not p.out and kind == "SYS_STATUS" and p.msg.battery_remaining >= 0:
            battery.append((t, float(p.msg.battery_remaining)))
    out = _json(folder / f"{name}.out.json")
    try:
        mission = yaml.safe_load((folder / f"{name}.mission.yaml").read_text()) or {}
    except (OSError, yaml.YAMLError):
        mission = {}
    # A SITL target's witness (executive.sitl.witness) heard the autopilot itself on a port of its own: where it
    # flew while the executive's link was out (a relay's outage) or after its executive was killed.
    by_time = {f.t: f for f in read_fixes(folder / f"{name}.autopilot.tlog")}
    by_time.update((f.t, f) for f in fixes_of(tlog.positions))  # one fix a moment: the executive's
    fixes = [by_time[t] for t in sorted(by_time)]
    if home_since is not None:
        homeward.append((home_since, float("inf")))
    return VehicleLogs(name, tlog, track_of(tlog), fixes, uploads, reached, currents, battery,
                       out if out else None, dict(mission.get("parameters") or {}), homeward)


def _json(path: Path) -> dict[str, Any]:
    try:
        text = path.read_text().strip()
    except OSError:
        return {}
    try:
        data = json.loads(text) if text else {}
    except ValueError:  # a run's stdout may hold more than its summary: the last line that is an object
        data = next((json.loads(line) for line in reversed(text.splitlines()) if line.startswith("{")
                     and _is_json(line)), {})
    return data if isinstance(data, dict) else {}


def _is_json(line: str) -> bool:
    try:
        json.loads(line)
    except ValueError:
        return False
    return True


def read_run_folder(folder: Path, world: FleetWorld) -> RunFolder:
    from executive.fleet.fleet_log import read_events
    state = _json(folder / "coordinator.json")
    pois = [(float(p["lat"]), float(p["lon"])) for p in state.get("pois") or ()]
    names = [v["name"] for v in world.fleet_document["vehicles"]]
    vehicles = {n: read_vehicle(folder, n) for n in names if (folder / f"{n}.tlog").exists()}
    alts = [None if p.get("alt") is None else float(p["alt"]) for p in state.get("pois") or ()]
    return RunFolder(folder, world, read_events(folder / "coordinator.jsonl"), state, _json(folder / "summary.json"),
                     pois, vehicles, alts)
