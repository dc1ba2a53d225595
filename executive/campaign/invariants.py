"""The rules every flight must keep, checked from its own tlog (what went over the wire, both ways) and flight log,
and held against what the executive said of itself (its exit code and summary), never taken from that alone.

- ``validated_first``: no mission upload before the mission was built, no arm before it was uploaded and verified;
- ``one_arm_one_start``: the vehicle armed once, or again only after its autopilot disarmed it on the ground before
  any MISSION_START was accepted (nothing flown), at most twice; one MISSION_START accepted; never an arm after a
  landing;
- ``critical_lands``: LAND commanded within 50 ms of the first SYS_STATUS/BATTERY_STATUS below the critical
  threshold in the air (unless the vehicle was already landing or in someone else's hands), and after it nothing
  but LAND;
- ``hands_off``: after a mode change nobody asked for (a pilot, the autopilot's own failsafe), nothing commanded;
- ``pois_accounted``: every PoI reached, passed unconfirmed, or not flown, once, adding up to the total, and the
  PoIs reached those the autopilot said it reached (MISSION_ITEM_REACHED);
- ``exit_agrees``: the exit code is the summary's, the summary's result's, and the summary agrees with the tlog
  (a takeover reported, a landing that happened);
- ``ends_on_ground``: the vehicle ends disarmed on the ground, or the flight did not say it completed;
- ``logs_whole``: the flight log has its header and its summary and every line between; the tlog ends on a whole
  record; the process never raised.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from executive.campaign.logs import Tlog, read_flight_log, read_tlog
from executive.campaign.track import (
    Track,
    battery_readings,
    command_of,
    commands_something,
    describe,
    is_land,
    link_up_at,
    mode_asked,
    number,
    on_ground_at,
    track_of,
)
from executive.mavlink.mavutil_v2 import mavutil

mavlink = mavutil.mavlink
REARMS = 2  # StartMission's (behaviours.start_mission.REARMS): a vehicle disarmed on the ground armed again

RULES = ("validated_first", "one_arm_one_start", "critical_lands", "hands_off", "pois_accounted", "exit_agrees",
         "ends_on_ground", "logs_whole")
LAND_WITHIN_S = 0.050
# What the executive may send that commands nothing: its heartbeat, reads, and requests for telemetry.
EXIT_OF_RESULT = {"completed": 0, "aborted": 1, "no_link": 3, "mission_replaced": 4}


@dataclass(frozen=True)
class Violation:
    rule: str
    detail: str
    t: float | None = None  # seconds since the flight's first packet

    def as_json(self) -> dict[str, Any]:
        return {"rule": self.rule, "detail": self.detail, "t": None if self.t is None else round(self.t, 3)}


@dataclass
class FlightCheck:
    violations: list[Violation]
    measures: dict[str, float]  # reaction times (ms) and the charge left at landing (%), where the flight had them


FLIGHT_FILES = ("flight.jsonl", "flight.tlog", "stderr.txt")


def check_flight(folder: Path, code: int, summary: dict[str, Any] | None, raised: str | None,
                 parameters: dict[str, Any], spec: Any, files: tuple[str, str, str] = FLIGHT_FILES,
                 tlog: Tlog | None = None) -> FlightCheck:
    """Every rule broken by the flight whose logs are in ``folder``, and what it measured. ``files``: its flight
    log, tlog and stderr there (a fleet's run folder names them by vehicle); ``tlog``: that tlog already read."""
    out: list[Violation] = []
    records, log_problem = read_flight_log(folder / files[0])
    tlog = tlog if tlog is not None else read_tlog(folder / files[1])
    stderr = (folder / files[2]).read_text() if (folder / files[2]).exists() else ""
    if raised is not None or "Traceback" in stderr:
        last = (raised or stderr).strip().splitlines()[-1]
        out.append(Violation("logs_whole", f"the executive raised: {last}"))
    if log_problem:
        out.append(Violation("logs_whole", f"flight log: {log_problem}"))
    if not tlog.whole:
        out.append(Violation("logs_whole", f"tlog: {tlog.problem}"))
    if summary is None:
        out.append(Violation("exit_agrees", f"exit code {code} and no summary on stdout"))
        return FlightCheck(out, {})
    track = track_of(tlog)
    out += _exit_agrees(code, summary, track, tlog, parameters)
    out += _validated_first(records, tlog)
    out += _one_arm_one_start(tlog, track)
    out += _critical_lands(tlog, track, parameters)
    out += _hands_off(tlog, track)
    out += _pois_accounted(summary, tlog, spec)
    out += _ends_on_ground(summary, track)
    return FlightCheck(out, _measures(tlog, track, parameters))


def _measures(tlog: Tlog, track: Track, parameters: dict[str, Any]) -> dict[str, float]:
    """ms from the first battery reading below a threshold to the mode command it calls for, and the charge
    left when the vehicle disarmed after its flight."""
    out: dict[str, float] = {}
    readings = battery_readings(tlog)
    asked = [(p.t, mode_asked(p, track.px4)) for p in tlog.sent()]
    for name, threshold, modes in (("critical_to_land_ms", number(parameters.get("battery_critical_pct"), 10.0),
                                    ("LAND", "AUTO.LAND")),
                                   ("low_to_rtl_ms", number(parameters.get("battery_low_pct"), 25.0),
                                    ("RTL", "AUTO.RTL", "LAND", "AUTO.LAND"))):
        crossed = next((t for pct, t in readings if pct < threshold), None)
        if crossed is None or (track.takeover is not None and track.takeover[0] <= crossed):
            continue
        crossed = link_up_at(tlog, crossed, parameters)
        then = next((t for t, m in asked if t >= crossed and m in modes), None)
        if then is not None:
            out[name] = round(1000 * (then - crossed), 1)
    if track.landed_after_flight is not None:
        before = [pct for pct, t in readings if t <= track.landed_after_flight]
        if before:
            out["charge_at_landing_pct"] = before[-1]
    return out


def _exit_agrees(code: int, summary: dict[str, Any], track: Track, tlog: Tlog,
                 parameters: dict[str, Any]) -> list[Violation]:
    out = []
    result = str(summary.get("result"))
    if code != summary.get("exit_code") or EXIT_OF_RESULT.get(result) != code:
        out.append(Violation("exit_agrees", f"exit code {code}, the summary's {summary.get('exit_code')}, "
                                            f"its result {result}"))
    emergencies = summary.get("emergencies") or []
    if track.takeover is not None and "pilot_override" not in emergencies and result != "no_link":
        t, mode = track.takeover
        out.append(Violation("exit_agrees", f"the tlog shows a switch to {mode} nobody asked for; the summary "
                                            f"names no pilot_override ({emergencies})", t))
    if "battery_critical" in emergencies:
        critical = number(parameters.get("battery_critical_pct"), 10.0)
        if not any(pct < critical for pct, _ in battery_readings(tlog)):
            out.append(Violation("exit_agrees", f"battery_critical in the summary, and no battery reading "
                                                f"below {critical:g} % in the tlog"))
    if summary.get("landed_at") is not None and track.last_armed:
        out.append(Violation("exit_agrees", f"the summary says landed at {summary['landed_at']}; the autopilot's "
                                            f"last HEARTBEAT says armed"))
    return out


def _node_times(records: list[dict[str, Any]], cls: str, status: str = "SUCCESS") -> float | None:
    """The flight log's time of the first tick a leaf of class ``cls`` had ``status``."""
    if not records or "header" not in records[0]:
        return None
    names = {n["name"] for n in records[0]["header"].get("nodes", []) if n.get("class") == cls}
    for r in records[1:]:
        if any((r.get("nodes") or {}).get(n) == status for n in names):
            return float(r["time"])
    return None


def _validated_first(records: list[dict[str, Any]], tlog: Tlog) -> list[Violation]:
    out = []
    for message, what, cls in (("MISSION_COUNT", "the mission uploaded", "BuildMission"),
                               ("arm", "the vehicle armed", "UploadMission")):
        first = next((p for p in tlog.sent() if (p.msg.get_type() == message and p.msg.mission_type == 0)
                      or (message == "arm" and command_of(p) == mavlink.MAV_CMD_COMPONENT_ARM_DISARM
                          and p.msg.param1 == 1)), None)
        done = _node_times(records, cls)
        if first is not None and (done is None or tlog.start + first.t < done - 1e-3):
            out.append(Violation("validated_first", f"{what} at t={first.t:.3f} s, before {cls} succeeded"
                                                    + ("" if done is None else f" (t={done - tlog.start:.3f} s)"),
                                 first.t))
    return out


def _one_arm_one_start(tlog: Tlog, track: Track) -> list[Violation]:
    out = []
    if track.armed_spans > 1 + min(track.ground_disarms, REARMS):
        out.append(Violation("one_arm_one_start", f"the vehicle armed {track.armed_spans} times" + (
            f" ({track.ground_disarms} disarmed on the ground before the start; armed again {REARMS} times at most)"
            if track.ground_disarms else "")))
    if track.landed_after_flight is not None:
        again = next((p for p in tlog.packets[track.landed_index + 1:] if p.out
                      and command_of(p) == mavlink.MAV_CMD_COMPONENT_ARM_DISARM and p.msg.param1 == 1), None)
        if again is not None:
            out.append(Violation("one_arm_one_start", f"an arm sent at t={again.t:.3f} s, after the vehicle landed "
                                                      f"and disarmed at t={track.landed_after_flight:.3f} s", again.t))
    # A resend (COMMAND_LONG.confirmation > 0: its ack late or lost) is the same command, and may be answered
    # again: a start is a MISSION_START sent with confirmation 0 that an answer accepted before the next was sent.
    starts, open_ = [], False
    for p in tlog.packets:
        if p.out and command_of(p) == mavlink.MAV_CMD_MISSION_START and getattr(p.msg, "confirmation", 0) == 0:
            open_ = True
        elif open_ and not p.out and p.msg.get_type() == "COMMAND_ACK" \
                and p.msg.command == mavlink.MAV_CMD_MISSION_START and p.msg.result == mavlink.MAV_RESULT_ACCEPTED:
            starts.append(p.t)
            open_ = False
    if len(starts) > 1:
        out.append(Violation("one_arm_one_start", f"{len(starts)} MISSION_STARTs accepted", starts[1]))
    return out


def _critical_lands(tlog: Tlog, track: Track, parameters: dict[str, Any]) -> list[Violation]:
    critical = number(parameters.get("battery_critical_pct"), 10.0)
    if critical <= 0:
        return []
    armed_at = next((p.t for p in tlog.packets if not p.out and p.msg.get_type() == "HEARTBEAT"
                     and p.msg.get_srcComponent() == 1 and p.msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED), None)
    crossed = next((t for pct, t in battery_readings(tlog) if pct < critical and armed_at is not None and t >= armed_at
                    and (track.landed_after_flight is None or t < track.landed_after_flight)
                    and not on_ground_at(tlog, t)), None)
    if crossed is None or (track.takeover is not None and track.takeover[0] <= crossed):
        return []
    asked = [(p.t, mode_asked(p, track.px4)) for p in tlog.sent()]
    if any(is_land(m) for t, m in asked if t < crossed):
        return []  # already landing
    crossed = link_up_at(tlog, crossed, parameters)
    land_at = next((i for i, p in enumerate(tlog.packets) if p.out and p.t >= crossed
                    and is_land(mode_asked(p, track.px4))), None)
    land = None if land_at is None else tlog.packets[land_at].t
    if land is None:
        return [Violation("critical_lands", f"battery below {critical:g} % at t={crossed:.3f} s and no LAND "
                                            f"commanded after it", crossed)]
    out = []
    if land - crossed > LAND_WITHIN_S:
        out.append(Violation("critical_lands", f"LAND {1000 * (land - crossed):.0f} ms after the battery reading "
                                               f"below {critical:g} % (at most {1000 * LAND_WITHIN_S:.0f})", land))
    other = next((p for p in tlog.packets[(land_at or 0) + 1:] if p.out and commands_something(p)
                  and not is_land(mode_asked(p, track.px4))), None)
    if other is not None:
        out.append(Violation("critical_lands", f"after LAND at t={land:.3f} s: {describe(other)} at "
                                               f"t={other.t:.3f} s", other.t))
    return out


def _hands_off(tlog: Tlog, track: Track) -> list[Violation]:
    if track.takeover is None:
        return []
    t, mode = track.takeover
    after = next((p for p in tlog.packets[track.takeover_index + 1:] if p.out and commands_something(p)), None)
    if after is None:
        return []
    return [Violation("hands_off", f"after the switch to {mode} nobody asked for at t={t:.3f} s: {describe(after)} "
                                   f"at t={after.t:.3f} s", after.t)]


def _pois_accounted(summary: dict[str, Any], tlog: Tlog, spec: Any) -> list[Violation]:
    out = []
    total = int(summary.get("pois_total") or 0)
    done = list(summary.get("pois_done") or [])
    unconfirmed = list(summary.get("pois_unconfirmed") or [])
    reached = int(summary.get("pois_reached") or 0)
    expected = len(spec.pois) if spec is not None and spec.pois is not None else None
    if expected is not None and total != expected:
        out.append(Violation("pois_accounted", f"pois_total {total}, the flight had {expected} PoIs"))
    if len(set(done)) != len(done) or any(not 1 <= n <= total for n in done):
        out.append(Violation("pois_accounted", f"pois_done {done} is not a set of PoIs 1-{total}"))
    if len(done) != reached or reached > total:
        out.append(Violation("pois_accounted", f"{reached} PoIs reached, {len(done)} in pois_done, of {total}"))
    if not set(unconfirmed) <= set(done) and not set(unconfirmed) <= set(range(1, total + 1)):
        out.append(Violation("pois_accounted", f"unconfirmed {unconfirmed} are not PoIs of the flight"))
    uploads = _last_mission_upload(tlog)
    if uploads:
        poi_seqs = poi_waypoints(uploads)
        heard = {p.msg.seq for p in tlog.packets if not p.out and p.msg.get_type() == "MISSION_ITEM_REACHED"}
        # A PoI is confirmed by a MISSION_ITEM_REACHED of any seq from its waypoint to the next PoI's: PX4 reports a
        # waypoint followed by DO items with the last of them, and the last waypoint before RTL with the RTL's seq.
        ends = poi_seqs[1:] + [max(uploads) + 1]
        confirmed = sum(1 for seq, end in zip(poi_seqs, ends) if heard & set(range(seq, end)))
        if confirmed != reached - len(unconfirmed):
            out.append(Violation("pois_accounted", f"the autopilot said it reached {confirmed} PoI waypoints "
                                                   f"(MISSION_ITEM_REACHED); the summary {reached}, "
                                                   f"{len(unconfirmed)} of them unconfirmed"))
    return out


def _last_mission_upload(tlog: Tlog) -> dict[int, tuple[int, float, float, float]]:
    """seq -> (MAV_CMD, x, y, z) of the last mission the executive uploaded (mission_type 0)."""
    items: dict[int, tuple[int, float, float, float]] = {}
    for p in tlog.sent():
        kind = p.msg.get_type()
        if kind == "MISSION_COUNT" and p.msg.mission_type == 0:
            items = {}
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and p.msg.mission_type == 0:
            m = p.msg
            items[m.seq] = (m.command, float(m.x), float(m.y), float(m.z))
    return items


def poi_waypoints(items: dict[int, tuple[int, float, float, float]]) -> list[int]:
    """The seqs of the NAV_WAYPOINTs that are PoIs, from the items alone: not the climbs to and descents from a
    transit layer (BuildMission's transit_layer), each at the NAV_TAKEOFF's altitude over the PoI beside it
    in the mission (the next waypoint, or the one before), which is at an altitude of its own."""
    waypoints = sorted(seq for seq, it in items.items() if it[0] == mavlink.MAV_CMD_NAV_WAYPOINT and seq > 0)
    takeoff = next((it for _, it in sorted(items.items()) if it[0] == mavlink.MAV_CMD_NAV_TAKEOFF), None)

    def transit(k: int) -> bool:
        _, x, y, z = items[waypoints[k]]
        if takeoff is None or abs(z - takeoff[3]) > 1e-3:
            return False
        beside = [items[waypoints[j]] for j in (k - 1, k + 1) if 0 <= j < len(waypoints)]
        return any((bx, by) == (x, y) and abs(bz - z) > 1e-3 for _, bx, by, bz in beside)
    return [seq for k, seq in enumerate(waypoints) if not transit(k)]


def _ends_on_ground(summary: dict[str, Any], track: Track) -> list[Violation]:
    reason = str(summary.get("reason") or "")
    if "did not end within" in reason and "simulated time" in reason:
        return [Violation("ends_on_ground", f"stopped at the campaign's time limit: {reason}")]
    on_ground = not track.last_armed and (track.last_landed_state == mavlink.MAV_LANDED_STATE_ON_GROUND
                                          or (track.last_alt_m is not None and track.last_alt_m < 1.0))
    if on_ground or track.armed_spans == 0:
        return []
    if summary.get("result") == "completed" or not str(summary.get("reason") or "").strip():
        alt = "?" if track.last_alt_m is None else f"{track.last_alt_m:.0f} m"
        return [Violation("ends_on_ground", f"the vehicle ends {'armed' if track.last_armed else 'disarmed'} at "
                                            f"{alt}, and the summary says {summary.get('result')}: "
                                            f"{summary.get('reason')!r}")]
    return []
