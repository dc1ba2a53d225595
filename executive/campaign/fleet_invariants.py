"""The rules every fleet mission must keep, read from its run folder only (the coordinator's log and state, each
vehicle's tlog and flight log) and the world it was given, never asked of the target that flew it:

- ``every_poi_accounted``: each PoI flown by exactly one vehicle (its tlog: a vehicle that was sent the PoI as a
  waypoint passed within the acceptance radius of it), or reported uncovered with a reason that holds (no vehicle
  flying its mission then; no vehicle with the charge for it by the estimate the allocation uses); a PoI flown by
  two because one dropped out unheard with it left (its API silent, its executive killed) and flew on is named in
  the measures' ``flown_twice`` with the reason, not a violation;
- ``separation``: no two airborne vehicles within ``horizontal_m`` while on one level (less than ``layer_m`` apart
  vertically, less the altitude hold: executive.fleet.positions.level_m; their GLOBAL_POSITION_INT, on the
  tlogs' shared clock), unless one was under a pilot or its own failsafe, or had just been thrown off its course
  (a push: its fixes jumped; until it can have flown back);
- ``reallocation_in_time``: each drop-out's PoIs not reached re-planned over the others within the limit (less
  the waits to ask again a survivor that refused for the moment), every one of them sent and accepted or
  reported uncovered;
- ``hands_off``: nothing commanded to a vehicle after a takeover (its tlog);
- ``ends_on_ground``: every vehicle ends disarmed on the ground (its tlog), unless its executive was killed or its
  run ended without a link, where its tlog cannot say;
- each vehicle's own single-vehicle rules (executive.campaign.invariants.check_flight), on its own files.
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass, replace
from typing import Any

from executive.campaign.fleet_logs import Fix, RunFolder, VehicleLogs
from executive.campaign.invariants import check_flight
from executive.fleet.positions import level_m
from executive.mavlink.mavutil_v2 import mavutil
from executive.mission.geodesy import distance_m

mavlink = mavutil.mavlink

FLEET_RULES = ("every_poi_accounted", "separation", "reallocation_in_time", "hands_off", "ends_on_ground")
VEHICLE_RULES = ("validated_first", "one_arm_one_start", "critical_lands", "pois_accounted", "exit_agrees",
                 "logs_whole")
RULES = FLEET_RULES + VEHICLE_RULES
ACCEPTANCE_M = 3.0  # within this of a PoI it counts as flown (the simulator's and ArduCopter's WPNAV_RADIUS 2 m)
GAP_M = 20.0  # fixes further apart than this (a sparse stream, a lost link) cut a turn by no more than half this
SAME_POINT_M = 1.0  # a waypoint this close to a PoI is that PoI
AIRBORNE_M = 1.0  # above its home: in the air
# And within this of a PoI's own altitude (the simulator says a waypoint reached within 1 m of it; ArduCopter's
# WPNAV target is at it): a fleet vehicle over it on its transit layer, or on its way down to it, has not flown it
# (seed 7, mission 49: bravo 1.2 m above its PoI when its EKF failsafe landed it, through the PoI).
VERTICAL_M = 1.0
BETWEEN_FIXES_M = 0.5  # how far a vehicle climbs or descends between two fixes (0.1 s at up to 5 m/s)
FIX_AGE_S = 1.0  # another vehicle's last position older than this is not compared
FIX_GAP_S = 2.0  # no fix for this long: the link was lost, and the tlog cannot say where the vehicle flew
REALLOCATION_LIMIT_S = 5.0  # from the drop-out seen to the survivors' answers, on the coordinator's clock
SLACK_S = 1.0  # the estimate's rounding
REPLAN_MARGIN_S = 10.0  # the flight the coordinator keeps back for the time to a survivor's own check
BATTERY_LOW_PCT = 25.0  # BatteryLow's default: the world's vehicles keep it
JUMP_M = 10.0  # fixes this far apart, faster than JUMP_MPS: thrown off course (a copter flies at 5-10 m/s)
JUMP_MPS = 25.0
CRUISE_MPS = 5.0  # the mission's cruise_speed_mps default: how fast a pushed vehicle flies back
PUSH_GRACE_S = 4.0  # the watch's look-ahead (2 s, executive.fleet.separation) and a pause's round trip


@dataclass(frozen=True)
class FleetViolation:
    rule: str
    detail: str
    vehicle: str | None = None
    t: float | None = None  # simulated seconds from the fleet's release (None: before it, or no time)

    def as_json(self) -> dict[str, Any]:
        return {"rule": self.rule, "vehicle": self.vehicle, "detail": self.detail,
                "t": None if self.t is None else round(self.t, 1)}


@dataclass
class FleetCheck:
    violations: list[FleetViolation]
    measures: dict[str, Any]  # min_separation_m, reallocation_s (list), makespan_ratio


def check_fleet(run: RunFolder, limit_s: float = REALLOCATION_LIMIT_S) -> FleetCheck:
    released = run.released_at()

    def since(t: float | None) -> float | None:
        return None if t is None or released is None else (t - released) * run.speedup

    out: list[FleetViolation] = []
    killed = {f.vehicle for f in run.world.fleet_faults if f.kind == "executive_killed"}
    twice: list[dict[str, Any]] = []
    out += every_poi_accounted(run, since, twice)
    found, closest = separation(run, since)
    out += found
    out += reallocation_in_time(run, limit_s)
    for name, v in run.vehicles.items():
        out += _vehicle_rules(run, v, name in killed, since)
        rebooted = any(f.startswith("reboot:") for f in run.world.sim_faults.get(name, ()))
        out += ends_on_ground(v, name in killed, rebooted)
    routes = (run.state.get("plan") or {}).get("routes") or {}
    missing = [n for n in run.world.personalities if n not in run.vehicles and routes.get(n)]
    if missing and run.summary:
        out.append(FleetViolation("logs_whole", f"no tlog of {', '.join(missing)} in the run folder"))
    measures: dict[str, Any] = {"min_separation_m": None if closest is None else round(closest, 1),
                                "reallocation_s": [round(float(e.get("accepted_s", 0.0)), 3)
                                                   for e in run.of_kind("reallocation") if e.get("left")]}
    measures["flown_twice"] = twice  # by a silent vehicle flying on and the survivor that took it: not a fault
    span = (run.summary.get("makespan") or {}) if run.summary else {}
    if span.get("planned_s") and span.get("flown_s"):
        measures["makespan_ratio"] = round(float(span["flown_s"]) / float(span["planned_s"]), 3)
    return FleetCheck(out, measures)


def flown_by(run: RunFolder, i: int) -> list[str]:
    """The vehicles that flew PoI ``i``: sent it as a waypoint, and passed within ACCEPTANCE_M of it (at its own
    altitude, within VERTICAL_M, where it has one) in its executive's hands: a pilot who took it over and
    landed it through the PoI did not fly it; nor did one passing over it on its way home (its autopilot in RTL
    or LAND: seed 7, mission 102, alpha's battery_low return 3 m from a PoI the re-plan gave charlie)."""
    lat, lon = run.pois[i]
    alt = run.poi_alts[i] if i < len(run.poi_alts) else None
    out = []
    for name, v in run.vehicles.items():
        sent = [(u, seq) for u in v.uploads for seq, w in u.waypoints.items()
                if distance_m(lat, lon, *w) <= SAME_POINT_M
                and (alt is None or seq not in u.alts or abs(u.alts[seq] - alt) <= VERTICAL_M)]
        if sent and (passed(v, lat, lon, alt, v.takeover_at) or any(_said_past(v, u, seq) for u, seq in sent)
                     or (alt is not None and passed(v, lat, lon, alt, v.takeover_at, VERTICAL_M + BETWEEN_FIXES_M)
                         and any(_said_reached(v, u, seq) for u, seq in sent))):
            out.append(name)
    return out


def _said_reached(v: VehicleLogs, upload: Any, seq: int) -> bool:
    """The autopilot said it reached that waypoint of that upload (MISSION_ITEM_REACHED) before any takeover:
    its word for the altitude, where the track passed over the PoI within BETWEEN_FIXES_M more than VERTICAL_M
    and its fixes straddle the moment (seed 7, mission 49: reached coming down at 1.5 m/s and climbing on, the
    nearest fix 1.04 m above the PoI)."""
    later = [u.t for u in v.uploads if u.t > upload.t]
    until = min(later[0] if later else math.inf, v.takeover_at if v.takeover_at is not None else math.inf)
    return any(upload.t <= t < until and s == seq for t, s in v.reached)


def _said_past(v: VehicleLogs, upload: Any, seq: int) -> bool:
    """Where the track has a gap (the link lost: no fix for FIX_GAP_S), the autopilot's word: it said it
    reached that waypoint of that upload (MISSION_ITEM_REACHED), or its mission went on past it
    (MISSION_CURRENT)."""
    after = [f.t for f in v.fixes if f.t >= upload.t]
    if not any(b - a > FIX_GAP_S for a, b in itertools.pairwise(after)):
        return False
    later = [u.t for u in v.uploads if u.t > upload.t]
    until = later[0] if later else float("inf")
    return any(upload.t <= t < until and s == seq for t, s in v.reached) \
        or any(upload.t <= t < until and s > seq for t, s in v.currents)


def passed(v: VehicleLogs, lat: float, lon: float, alt: float | None = None, until: float | None = None,
           vertical_m: float = VERTICAL_M) -> bool:
    """Whether ``v``'s track came within ACCEPTANCE_M of the point: its fixes joined by straight lines (a
    turn at the point cut by half the line between the fixes either side of it, GAP_M at most), but for a jump
    (thrown off course: _jumped), a line it never flew. With ``alt`` (above home), only where it flew within
    ``vertical_m`` of that altitude; with ``until``, only before then; never on its way home (``v.homeward``)."""
    from executive.sim.geometry import ne_to

    def level(rel_m: float) -> bool:
        return alt is None or abs(rel_m - alt) <= vertical_m
    def working(f: Fix) -> bool:
        return not any(start <= f.t < end for start, end in v.homeward)
    fixes = v.fixes if until is None else [f for f in v.fixes if f.t < until]
    if any(distance_m(lat, lon, f.lat, f.lon) <= ACCEPTANCE_M and level(f.rel_m) and working(f) for f in fixes):
        return True
    for a, b in itertools.pairwise(fixes):
        if (a.rel_m < AIRBORNE_M and b.rel_m < AIRBORNE_M) or _jumped(a, b) or not (level(a.rel_m) or level(b.rel_m)) \
                or not (working(a) and working(b)):
            continue
        an, ae = ne_to(lat, lon, a.lat, a.lon)
        bn, be = ne_to(lat, lon, b.lat, b.lon)
        dn, de = bn - an, be - ae
        length2 = dn * dn + de * de
        if length2 == 0.0:
            continue
        k = max(0.0, min(1.0, -(an * dn + ae * de) / length2))
        if math.hypot(an + k * dn, ae + k * de) <= ACCEPTANCE_M + min(math.sqrt(length2), GAP_M) / 2:
            return True
    return False


def every_poi_accounted(run: RunFolder, since: Any, twice: list[dict[str, Any]] | None = None) -> list[FleetViolation]:
    """The rule's violations; ``twice`` gets each PoI flown twice because a silent vehicle flew on (not one)."""
    out: list[FleetViolation] = []
    work = run.world.fleet_document.get("work")
    if isinstance(work, list) and run.pois and len(work) != len(run.pois):
        out.append(FleetViolation("every_poi_accounted", f"the coordinator has {len(run.pois)} PoIs, the world "
                                                         f"{len(work)}"))
    reported = {int(k): str(v) for k, v in (run.state.get("uncovered") or {}).items()}
    for p in (run.summary.get("pois") or ()):
        if p.get("uncovered") and p.get("flown_by") is None:
            reported.setdefault(int(p["n"]) - 1, str(p["uncovered"]))
    when = {int(e["poi"]) - 1: float(e["time"]) for e in run.of_kind("uncovered") if "poi" in e}
    silent = _silent_dropouts(run)
    for i in range(len(run.pois)):
        by = flown_by(run, i)
        why = _flew_on(silent, i, by)
        if len(by) == 2 and why is not None:
            if twice is not None:
                twice.append({"poi": i + 1, "vehicles": by, "reason": why})
        elif len(by) > 1:
            out.append(FleetViolation("every_poi_accounted", f"PoI {i + 1} flown by {len(by)} vehicles: "
                                                             f"{', '.join(by)}", by[1]))
        elif not by and i not in reported:
            out.append(FleetViolation("every_poi_accounted", f"PoI {i + 1} flown by no vehicle, and not reported "
                                                             f"uncovered"))
        elif not by:
            problem = reason_problem(run, i, reported[i], when.get(i))
            if problem:
                out.append(FleetViolation("every_poi_accounted", f"PoI {i + 1} reported uncovered "
                                                                 f"({reported[i]}): {problem}", None,
                                          since(when.get(i))))
    return out


# The coordinator's drop-out reasons (executive.fleet.dropouts, coordinator) for an API silent, an executive killed.
SILENT = ("has not answered", "ended without a summary")


def _silent_dropouts(run: RunFolder) -> dict[str, tuple[str, set[int]]]:
    """Each vehicle dropped out unheard (its API silent, its executive killed): its reason and the PoIs it left."""
    out: dict[str, tuple[str, set[int]]] = {}
    for e in run.of_kind("dropout"):
        reason = str(e.get("message", ""))
        if any(s in reason for s in SILENT):
            out[str(e.get("vehicle"))] = (reason.split("; ")[0], {int(i) for i in e.get("left") or ()})
    return out


def _flew_on(silent: dict[str, tuple[str, set[int]]], i: int, by: list[str]) -> str | None:
    """Why PoI ``i``, flown by ``by``, was flown twice with no fault: one of them dropped out unheard with it left,
    flew its uploaded route on (as its autopilot does with no ground station), and another took it in the re-plan."""
    for name in by if len(by) == 2 else ():
        if name in silent and i in silent[name][1]:
            other = next(n for n in by if n != name)
            return (f"{silent[name][0]}; it flew its uploaded route on, and {other} took the PoI in the re-plan "
                    f"(a possibly flown twice PoI, executive.fleet.silent)")
    return None


def _dropped_before(run: RunFolder, t: float) -> set[str]:
    return {str(e.get("vehicle")) for e in run.of_kind("dropout") if float(e["time"]) <= t}


def _flying_its_mission(v: VehicleLogs, t: float) -> bool:
    """Airborne at ``t``, in no one else's hands, and with a PoI of its last upload still ahead of it."""
    fix = v.fix_at(t)
    if fix is None or fix.rel_m < AIRBORNE_M or (v.takeover_at is not None and v.takeover_at <= t):
        return False
    uploads = [u for u in v.uploads if u.t <= t]
    if not uploads or not uploads[-1].waypoints:
        return False
    last_reached = max((seq for at, seq in v.reached if uploads[-1].t <= at <= t), default=0)
    return last_reached < max(uploads[-1].waypoints)


def reason_problem(run: RunFolder, i: int, reason: str, t: float | None) -> str | None:
    """Why the reason a PoI was left uncovered does not hold, or None."""
    if t is None:
        return None  # the first allocation's: nothing was flown (bt-exec fleet refuses such a plan)
    survivors = [v for n, v in run.vehicles.items() if n not in _dropped_before(run, t) and _flying_its_mission(v, t)]
    if "no vehicle is still flying its mission" in reason:
        if survivors:
            return f"{', '.join(v.name for v in survivors)} still flew its mission then (its tlog)"
        return None
    if "has the charge" in reason:
        able = [v.name for v in survivors if _could_take(run, v, i, t)]
        if able:
            return f"by the allocation's estimate {', '.join(able)} had the charge for it then"
    return None  # a vehicle's own refusal: its own checks of a change in flight said so


def _could_take(run: RunFolder, v: VehicleLogs, i: int, t: float) -> bool:
    """By the allocation's estimate (its VehicleStart: where it was, its charge, its own PoIs still ahead and those
    the same re-allocation gave it), could ``v`` have flown PoI ``i`` as well at ``t``?"""
    from executive.fleet.allocation import VehicleStart
    from executive.mission.types import Poi
    fix, charge = v.fix_at(t), v.charge_at(t)
    if fix is None or charge is None:
        return False
    home = run.world.homes()[v.name]
    route = _route_parameters(run).get(v.name)
    if route is None:
        return False
    upload = [u for u in v.uploads if u.t <= t][-1]
    last = max((seq for at, seq in v.reached if upload.t <= at <= t), default=0)
    keep = [Poi(lat, lon) for seq, (lat, lon) in sorted(upload.waypoints.items()) if seq > last]
    # And what the same re-allocation gave it: "with the rest of its route" counts those too.
    plan = next((r for r in run.of_kind("reallocation") if float(r["time"]) >= t), None)
    given = [int(j) for j in ((plan or {}).get("routes") or {}).get(v.name) or () if 0 <= int(j) < len(run.pois)]
    keep += [Poi(*run.pois[j]) for j in given if j != i]
    start = VehicleStart.planned(v.name, (fix.lat, fix.lon), home[:2], _flown_route(v, route, t), charge_pct=charge,
                                 airborne=True)
    new = Poi(*run.pois[i])
    best = min(start.flight_s(keep[:k] + [new] + keep[k:]) for k in range(len(keep) + 1))
    return best + SLACK_S + REPLAN_MARGIN_S < start.budget_s


def _flown_route(v: VehicleLogs, route: Any, t: float) -> Any:
    """``route`` as the coordinator plans a survivor with it at ``t`` (executive.mission.changes.flown_parameters:
    the endurance its pack has shown since it was first airborne, by its tlog, and the reserve its ChangeMission
    keeps above BatteryLow's)."""
    from executive.mission.changes import flown_parameters
    up = next((f for f in v.fixes if f.rel_m >= AIRBORNE_M), None)
    first, now = (v.charge_at(up.t), v.charge_at(t)) if up is not None else (None, None)
    if up is None or first is None or now is None:
        return flown_parameters(route, 0.0, 0.0, BATTERY_LOW_PCT)
    return flown_parameters(route, t - up.t, first - now, BATTERY_LOW_PCT)


def _route_parameters(run: RunFolder) -> dict[str, Any]:
    """What each vehicle's PlanRoute plans with, from the world's fleet file (as the allocation has it)."""
    if not hasattr(run, "_routes"):
        from executive.fleet.file import load_fleet
        fleet = load_fleet(run.folder / "fleet.yaml")
        run.__dict__["_routes"] = {v.name: v.route_parameters() for v in fleet.vehicles}
    routes: dict[str, Any] = run.__dict__["_routes"]
    return routes


def separation(run: RunFolder, since: Any) -> tuple[list[FleetViolation], float | None]:
    """Each pair's loss of separation (at its first, how close at the closest), and the closest two airborne
    vehicles came horizontally."""
    sep = run.world.fleet_document.get("separation") or {}
    horizontal, layer = float(sep.get("horizontal_m", 15.0)), float(sep.get("layer_m", 5.0))
    level = level_m(layer)
    samples = sorted((f.t, name, f) for name, v in run.vehicles.items() for f in v.fixes)
    times = {name: [f.t for f in v.fixes] for name, v in run.vehicles.items()}
    out: list[FleetViolation] = []
    closest: float | None = None
    broken: dict[tuple[str, str], tuple[int, float]] = {}  # pair -> its violation in out, the closest it came
    pushed = {name: _pushes(v) for name, v in run.vehicles.items()}
    for t, name, f in samples:
        if f.rel_m < AIRBORNE_M:
            continue
        for other, v in run.vehicles.items():
            if other == name:
                continue
            k = bisect.bisect_right(times[other], t) - 1
            if k < 0 or t - v.fixes[k].t > FIX_AGE_S or v.fixes[k].rel_m < AIRBORNE_M:
                continue
            g = v.fixes[k]
            h = distance_m(f.lat, f.lon, g.lat, g.lon)
            closest = h if closest is None else min(closest, h)
            pair = (name, other) if name < other else (other, name)
            if h >= horizontal or abs(f.alt_m - g.alt_m) >= level or h >= broken.get(pair, (0, horizontal))[1]:
                continue
            exempt = [n for n in pair if (run.vehicles[n].takeover_at or float("inf")) <= t
                      or any(a <= t <= b for a, b in pushed[n])]
            if exempt:
                continue
            detail = (f"{pair[0]} and {pair[1]} {h:.1f} m apart horizontally and {abs(f.alt_m - g.alt_m):.1f} m "
                      f"vertically (horizontal_m {horizontal:g}, layer_m {layer:g}), both airborne and in the "
                      f"executives' hands")
            if pair in broken:  # closer still: the detail says how close (and when), t when it was first lost
                i, at = broken[pair][0], since(t)
                out[i] = replace(out[i], detail=detail + ("" if at is None else f", at t={at:.1f} s"))
            else:
                i = len(out)
                out.append(FleetViolation("separation", detail, pair[1], since(t)))
            broken[pair] = (i, h)
    return out, closest


def _pushes(v: VehicleLogs) -> list[tuple[float, float]]:
    """When the vehicle was thrown off its course (a gust, a GPS glitch: the world's push_towards, push:M/B@T): its
    own fixes jumped JUMP_M or more, faster than any copter flies. The separation it loses there is nobody's doing;
    from the jump until it can have flown back (at CRUISE_MPS) and the watch seen and held the pair (PUSH_GRACE_S)
    the pair is not held to the rule."""
    out = []
    for a, b, c in zip(v.fixes, v.fixes[1:], v.fixes[2:], strict=False):
        jump = distance_m(a.lat, a.lon, b.lat, b.lon)
        # And it stays thrown: a copy stamped late (a SITL witness's fixes merged with the executive's) comes back.
        stays = distance_m(b.lat, b.lon, c.lat, c.lon) < jump / 2
        if _jumped(a, b) and stays:
            out.append((a.t, b.t + jump / CRUISE_MPS + PUSH_GRACE_S))
    return out


def _jumped(a: Any, b: Any) -> bool:
    """From fix ``a`` to fix ``b`` JUMP_M or more, faster than any copter flies (JUMP_MPS)."""
    jump = distance_m(a.lat, a.lon, b.lat, b.lon)
    return jump >= JUMP_M and jump >= JUMP_MPS * (b.t - a.t)


def reallocation_in_time(run: RunFolder, limit_s: float = REALLOCATION_LIMIT_S) -> list[FleetViolation]:
    out = []
    reallocations = run.of_kind("reallocation")
    for e in run.of_kind("dropout"):
        left = list(e.get("left") or ())
        if not left:
            continue
        name = e.get("vehicle")
        r = next((r for r in reallocations if r.get("dropped") == name and float(r["time"]) >= float(e["time"])),
                 None)
        if r is None:
            out.append(FleetViolation("reallocation_in_time", f"{name} dropped out with {len(left)} PoIs not "
                                                              f"reached, and they were never re-planned", name))
            continue
        # The coordinator's own time: the waits before asking again a survivor that refused for the moment (on
        # the ground without a position yet, climbing, resynchronising) are the survivor's, not the re-plan's.
        waited = float(r.get("waited_s", 0.0))
        seconds = float(r.get("accepted_s", 0.0)) - waited
        if seconds > limit_s:
            out.append(FleetViolation("reallocation_in_time", f"{name}'s {len(left)} PoIs re-planned in "
                                                              f"{seconds:.2f} s (at most {limit_s:g})"
                                      + (f", besides {waited:.0f} s waiting to ask again" if waited else ""), name))
        accepted = {i for s in r.get("sent") or () if s.get("accepted") for i in s.get("pois") or ()}
        accepted |= {int(i) for kept in (r.get("kept") or {}).values() for i in kept}  # a survivor's already
        uncovered = {int(u[0]) for u in r.get("uncovered") or ()}
        # What the re-plan took as left: a PoI the vehicle reached after its drop-out was seen (its failsafe's
        # mode not yet taken) is not re-planned; every_poi_accounted holds it to its tlog.
        replanned = set(left) & set(r["left"]) if r.get("left") is not None else set(left)
        lost = sorted(replanned - accepted - uncovered)
        if lost:
            out.append(FleetViolation("reallocation_in_time", f"{name}'s PoIs {', '.join(str(i + 1) for i in lost)} "
                                                              f"neither taken by a survivor nor reported uncovered",
                                      name))
    return out


def _vehicle_rules(run: RunFolder, v: VehicleLogs, killed: bool, since: Any) -> list[FleetViolation]:
    """Its single-vehicle rules, on its own files; for an executive killed, only hands_off (its logs stop)."""
    files = (f"{v.name}.flight.jsonl", f"{v.name}.tlog", f"{v.name}.err.log")
    out = []
    if killed or v.out is None:
        from executive.campaign.invariants import _hands_off
        found = _hands_off(v.tlog, v.track)
        if v.out is None and not killed and run.summary:
            out.append(FleetViolation("exit_agrees", "its run wrote no summary (NAME.out.json)", v.name))
    else:
        check = check_flight(run.folder, int(v.out.get("exit_code", -1)), v.out, None, v.parameters, None, files,
                             v.tlog)
        # Its own pois_accounted reads the last upload's MISSION_ITEM_REACHED: a vehicle given a drop-out's PoIs
        # in flight was uploaded again, and what it reached before is every_poi_accounted's to judge.
        skip = {"ends_on_ground"} | ({"pois_accounted"} if len(v.uploads) > 1 else set())
        found = [x for x in check.violations if x.rule not in skip]
    return out + [FleetViolation(x.rule, x.detail, v.name, since(None if x.t is None else v.tlog.start + x.t))
                  for x in found]


def ends_on_ground(v: VehicleLogs, killed: bool, rebooted: bool = False) -> list[FleetViolation]:
    """``rebooted``: its autopilot was given a reboot: one in the air falls, disarmed (the simulator's, as the
    single-vehicle campaign's reboot class)."""
    if killed or (v.out or {}).get("result") == "no_link" or v.track.armed_spans == 0:
        return []
    t = v.track
    if rebooted and not t.last_armed:
        return []
    on_ground = t.last_landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
    if not t.last_armed and (on_ground or (t.last_alt_m is not None and t.last_alt_m < 1.0)):
        return []
    alt = "?" if t.last_alt_m is None else f"{t.last_alt_m:.0f} m"
    return [FleetViolation("ends_on_ground", f"{v.name} ends {'armed' if t.last_armed else 'disarmed'} at {alt} "
                                             f"(its tlog's last HEARTBEAT and position)", v.name)]

