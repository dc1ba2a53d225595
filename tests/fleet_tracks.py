"""How close a fleet's vehicles came, from each vehicle's own telemetry log (``NAME.tlog`` in the run folder), not
from the coordinator's view: every GLOBAL_POSITION_INT each autopilot sent, paired in time with the others'."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path

from executive.fleet.positions import level_m
from executive.mavlink.mavutil_v2 import mavutil

PAIRED_S = 0.5  # two positions this close in time are one moment
AIRBORNE_M = 1.0  # above home, and armed


@dataclass(frozen=True)
class Sample:
    t: float
    lat: float
    lon: float
    alt_msl_m: float
    alt_rel_m: float
    airborne: bool
    way_home: bool  # the mission's final item (the RTL item current in AUTO) or RTL / LAND


def samples(tlog: Path) -> list[Sample]:
    log = mavutil.mavlink_connection(str(tlog))
    raw: list[tuple[float, float, float, float, float, bool, int | None, str]] = []
    armed, seq, mode = False, None, ""
    while (msg := log.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT", "MISSION_CURRENT"])) is not None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.get_srcComponent() == mavutil.mavlink.MAV_COMP_ID_AUTOPILOT1 and \
                    msg.autopilot != mavutil.mavlink.MAV_AUTOPILOT_INVALID:  # not the executive's own
                armed = bool(msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                mode = mavutil.mode_string_v10(msg)
        elif kind == "MISSION_CURRENT":
            seq = msg.seq
        else:
            raw.append((msg._timestamp, msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0, msg.relative_alt / 1000.0,
                        armed and msg.relative_alt / 1000.0 > AIRBORNE_M, seq, mode))
    final = max((r[6] for r in raw if r[6] is not None), default=None)
    return [Sample(t, lat, lon, alt, rel, up, mode in ("RTL", "LAND") or (seq is not None and seq == final))
            for t, lat, lon, alt, rel, up, seq, mode in raw]


@dataclass(frozen=True)
class Closest:
    vehicles: tuple[str, str]
    horizontal_m: float
    vertical_m: float


def _taking_off(track: list[Sample], layer_m: float) -> float:
    """When it first reached its layer (within 1 m of ``layer_m`` above its home): its take-off ends there."""
    return next((s.t for s in track if s.airborne and s.alt_rel_m >= layer_m - 1.0), math.inf)


def closest_on_one_level(run: Path, names: list[str], layer_m: float, way_home: bool = True,
                         take_off: dict[str, float] | None = None,
                         unheld: dict[str, float] | None = None) -> Closest | None:
    """The closest two airborne vehicles came horizontally with less than ``layer_m`` between them vertically
    (with ``way_home``: while either flew its way home; with ``take_off``, each vehicle's layer: while either
    climbed to its layer instead); None if never. ``unheld``: a vehicle's tlog time from which an emergency flew
    it (its drop-out): the coordinator never holds an emergency's return, and its samples from then on count
    for no pair."""
    tracks = {n: samples(run / f"{n}.tlog") for n in names}
    for name, since in (unheld or {}).items():
        tracks[name] = [s for s in tracks[name] if s.t < since]
    up_at = {n: _taking_off(tracks[n], take_off[n]) for n in names} if take_off is not None else {}
    best: Closest | None = None
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            times = [s.t for s in tracks[b]]
            for p in tracks[a]:
                k = bisect.bisect_left(times, p.t)
                near = [tracks[b][j] for j in (k - 1, k) if 0 <= j < len(times)]
                q = min(near, key=lambda s: abs(s.t - p.t), default=None)
                if q is None or abs(q.t - p.t) > PAIRED_S or not (p.airborne and q.airborne):
                    continue
                if take_off is not None:
                    if not (p.t < up_at[a] or q.t < up_at[b]):
                        continue
                elif way_home and not (p.way_home or q.way_home):
                    continue
                v = abs(p.alt_msl_m - q.alt_msl_m)
                if v >= level_m(layer_m):
                    continue
                h = math.hypot((p.lon - q.lon) * 111_195.0 * math.cos(math.radians(p.lat)), (p.lat - q.lat) * 111_195.0)
                if best is None or h < best.horizontal_m:
                    best = Closest((a, b), h, v)
    return best
