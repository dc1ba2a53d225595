"""A run's result, the summary printed at its end and written to its log, and how its PoIs and landing are
counted. Only a flight imports it: ``bt-exec check`` needs the exit codes of :mod:`executive.tree.outcome` alone."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from executive.mission.geodesy import distance_m
from executive.schema.counts import noun_for
from executive.tree.outcome import Outcome


@dataclass(frozen=True)
class LinkTally:
    """The link's own counts, taken once, when it is closed: the summary, the flight log and the link's closing
    line say the same figures."""

    bad_frames: int = 0
    signing: dict[str, int] | None = None


@dataclass
class RunResult:
    result: Outcome
    reason: str
    pois_total: int = 0
    pois_reached: int = 0
    pois_unconfirmed: tuple[int, ...] = ()
    pois_done: tuple[int, ...] = ()  # every PoI reached, by its number in the file, with a resumed flight's before
    resumed_from: str | None = None
    emergency: str | None = None
    emergencies: list[str] = field(default_factory=list)
    duration_s: float = 0.0
    upload_s: float | None = None
    upload_refusals: tuple[str, ...] = ()  # transient MISSION_ACK refusals answered with a fresh upload
    route: dict[str, Any] | None = None  # RoutePlan.summary() when PlanRoute ran
    ticks: int = 0
    link_outages: int = 0
    autopilot_reboots: int = 0  # times the autopilot's time since boot went back during the run
    bad_frames: int = 0
    tick_ms: dict[str, float] | None = None  # how long a tick took: median, 99th percentile, max
    signing: dict[str, int] | None = None  # with --signing-key: messages verified, and dropped by kind
    fence: dict[str, Any] | None = None  # the autopilot's fence: mode, what was uploaded, parameters written
    landed_at: str | None = None  # on the ground at the end: home, a rally point, or how far from home
    changes: dict[str, Any] | None = None  # the mission's changes in flight (MissionChanges.summary), or None

    @property
    def exit_code(self) -> int:
        return self.result.exit_code

    def summary(self) -> dict[str, Any]:
        """Every field, always (also for a run that never found its autopilot)."""
        return {
            "result": self.result, "reason": self.reason, "exit_code": self.exit_code,
            "pois_total": self.pois_total, "pois_reached": self.pois_reached,
            "pois_unconfirmed": list(self.pois_unconfirmed), "pois_done": list(self.pois_done),
            "resumed_from": self.resumed_from,
            "emergency": self.emergency, "emergencies": self.emergencies,
            "duration_s": round(self.duration_s, 3),
            "upload_s": None if self.upload_s is None else round(self.upload_s, 3),
            "upload_refusals": list(self.upload_refusals),
            "route": self.route, "ticks": self.ticks, "link_outages": self.link_outages,
            "autopilot_reboots": self.autopilot_reboots, "bad_frames": self.bad_frames, "tick_ms": self.tick_ms,
            "signing": self.signing,
            "fence": self.fence, "landed_at": self.landed_at, "changes": self.changes,
        }

    def line(self) -> str:
        text = (f"{self.result}: {self.reason} ({self.pois_reached}/{self.pois_total} "
                f"{noun_for(self.pois_total, 'PoI')}, {self.duration_s:.1f} s)")
        if self.pois_unconfirmed:
            text += f"; PoI {', '.join(map(str, self.pois_unconfirmed))} passed without MISSION_ITEM_REACHED heard"
        if self.autopilot_reboots:
            text += f"; the autopilot rebooted {self.autopilot_reboots} time(s) during the run"
        return text


LANDED_AT_M = 15.0  # a landing this close to home or a rally point is there (RTL's own accuracy, GPS drift)


def landed_at(t: Any, fence: Any, home: tuple[float, float] | None = None) -> str | None:
    """Where a vehicle on the ground at the end stands: "home", "rally point N", or its distance from home;
    ``home`` is the flight's (as it was in the air), else the autopilot's now."""
    home = home or t.home
    if not t.on_ground or t.armed or t.lat_deg is None or t.lon_deg is None or home is None:
        return None
    places = [("home", home[0], home[1])] + [(f"rally point {n}", r.lat, r.lon)
                                                  for n, r in enumerate(fence.rally, start=1)]
    name, d = min(((n, distance_m(lat, lon, t.lat_deg, t.lon_deg)) for n, lat, lon in places), key=lambda x: x[1])
    if d <= LANDED_AT_M:
        return name
    return f"{distance_m(home[0], home[1], t.lat_deg, t.lon_deg):.0f} m from home"


def pois_accounted(progress: Any, route: Any, changes: Any, mission: Any,
                   pois: Any) -> tuple[int, int, tuple[int, ...], set[int]]:
    """(total, reached, unconfirmed, done): the summary's PoIs, each by its number in the file (a resumed flight's
    earlier ones in ``done``), through the route's order, or, after a change in flight, the numbers the PoIs
    kept (executive.mission.changes)."""
    from executive.mission.progress import numbers_in_file
    done = set(mission.done_before)
    if changes is not None and changes.history:
        now = changes.reached(progress)
        unconfirmed = tuple(sorted(changes.ids[k - 1] for k in (progress.pois_unconfirmed if progress else ())
                                   if 0 < k <= len(changes.ids) and changes.ids[k - 1] not in changes.done))
        return changes.pois_total, len(now), unconfirmed, done | now
    if progress is not None:
        done |= numbers_in_file(progress.reached, route.order if route is not None else None, mission.poi_numbers)
        return progress.pois_total, progress.pois_reached, progress.pois_unconfirmed, done
    return (len(pois) if pois else 0), 0, (), done
