"""The mission's value types: PoIs and the plan that goes up (progress through it and how its upload went are
:mod:`executive.mission.progress`, a flight's alone)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import TYPE_CHECKING

from executive.mavlink.mission_items import MissionItem

if TYPE_CHECKING:
    from executive.mission.progress import Progress



def __getattr__(name: str) -> object:
    """``Progress`` and ``UploadReport`` (now in executive.mission.progress) still import from here, loaded on
    first use so that ``check`` does not build them."""
    if name in ("Progress", "UploadReport"):
        from executive.mission import progress
        return getattr(progress, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

class EndAction(StrEnum):
    """How a flight ends, or is ended: back home and land (the autopilot's RTL), or land where it is. A mission's
    ``end`` (PlanRoute, BuildMission, EndMission), an abort's ``action`` (the onboard API, ``bt-exec abort``) and
    the stopping ``on_stop`` of a mission file (StopAction, with ``continue``) say one of these."""

    RTL = "rtl"
    LAND = "land"


END_ACTIONS = tuple(a.value for a in EndAction)  # a port's choices, as the mission file writes them


class PoiUse(StrEnum):
    """What a mission file (QGC WPL, ``.plan``) is for: its waypoints as PoIs, or its own items uploaded as they are."""

    POIS = "pois"
    MISSION = "mission"


@dataclass(frozen=True)
class Poi:
    """A point of interest. ``alt``, ``hold_s`` and ``photo`` left None take the mission's own."""

    lat: float
    lon: float
    photo: bool | None = None
    alt: float | None = None  # metres above home
    hold_s: float | None = None
    name: str | None = None
    where: str = field(default="", compare=False)  # file:line (or byte offset, or JSON path) it came from
    trigger_m: float | None = None  # from here on a photo every this many metres (DO_SET_CAM_TRIGG_DIST); 0 stops
    in_run: bool = False  # the leg to it continues a survey's run: never lifted to a transit layer

    def label(self, number: int) -> str:
        """"PoI 3 'tower'" for messages (``number`` is 1-based)."""
        return f"PoI {number}" + (f" {self.name!r}" if self.name else "")


def check_coordinate(lat: float, lon: float) -> str | None:
    """Why (lat, lon) is no place on Earth, or None."""
    if not (math.isfinite(lat) and math.isfinite(lon)):
        return f"coordinate ({lat}, {lon}) is not a finite number"
    if not -90.0 <= lat <= 90.0:
        return f"latitude {lat} is outside -90..90"
    if not -180.0 <= lon <= 180.0:
        return f"longitude {lon} is outside -180..180"
    return None


def check_poi_position(lat: float, lon: float) -> str | None:
    """Why (lat, lon) cannot be a PoI: no place on Earth, or 0/0 (which PoI formats never mean)."""
    problem = check_coordinate(lat, lon)
    if problem is None and lat == 0.0 and lon == 0.0:
        return "position 0, 0 (in the Gulf of Guinea) is an unset coordinate, not a PoI"
    return problem


def poi_digest(pois: tuple[Poi, ...] | list[Poi]) -> str:
    """A short digest of the PoIs' positions in order (to 1e-7 degrees, MISSION_ITEM_INT's resolution): a flight
    log's, to tell whether a resumed mission flies the same PoIs."""
    import hashlib
    text = ";".join(f"{p.lat:.7f},{p.lon:.7f}" for p in pois)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class MissionPlan:
    items: tuple[MissionItem, ...]
    poi_seqs: tuple[int, ...]  # seq of the NAV_WAYPOINT for PoI i
    end_seq: int  # seq of the final item (RTL / LAND for a built mission)
    home_slot: bool  # seq 0 is the autopilot's home (ArduPilot)
    lands: bool = True  # the final item puts the vehicle on the ground (RTL, LAND); else it holds there
    detour_seqs: tuple[int, ...] = ()  # waypoints of no PoI: around a fence zone, and transit_seqs
    built_with: object = field(default=None, compare=False)  # the BuildParameters it was built with (to rebuild)
    transit_seqs: tuple[int, ...] = ()  # of detour_seqs, the climbs to and descents from the transit layer

    def progress(self, reached: tuple[int, ...], highest_seq: int | None) -> Progress:
        """PoIs reached (MISSION_ITEM_REACHED seen) or passed (MISSION_CURRENT went beyond them).

        A PoI passed while no MISSION_ITEM_REACHED was heard (a link outage)
        still counts as reached, and is listed in ``pois_unconfirmed`` (1-based).
        PX4 reports a waypoint followed by DO items as reached with the seq of
        the last of those DO items, and the last item before its RTL item with
        the RTL's seq (../shared/px4-sitl/README.md), so any seq from the PoI's
        waypoint up to the next PoI (or up to and including the final item)
        confirms it.
        """
        from executive.mission.progress import Progress
        seen = set(reached)
        passed = highest_seq if highest_seq is not None else -1
        done: list[int] = []
        unconfirmed = []
        bounds = self.poi_seqs[1:] + (self.end_seq + 1,)
        for number, (seq, after) in enumerate(zip(self.poi_seqs, bounds), start=1):
            if any(s in seen for s in range(seq, after)):
                done.append(number)
            elif passed > seq:
                done.append(number)
                unconfirmed.append(number)
        return Progress(len(done), len(self.poi_seqs), highest_seq, tuple(unconfirmed), tuple(done))

    def confirmed_late(self, progress: Progress, reached: tuple[int, ...]) -> Progress:
        """``progress`` held to what MISSION_ITEM_REACHED said by the end of the run (``reached``): the unconfirmed
        PoIs it confirms are no longer unconfirmed, and a PoI it reached that ``progress`` never counted counts.
        Its copy that got through may come after MonitorMission ended: PX4 repeats each for 10 s and a noisy link
        loses the first ones; an emergency may halt MonitorMission as the vehicle reaches a PoI."""
        late = self.progress(reached, progress.current_seq)
        confirmed = set(late.reached) - set(late.pois_unconfirmed)
        done = tuple(sorted(set(progress.reached) | confirmed))
        unconfirmed = tuple(n for n in progress.pois_unconfirmed if n not in confirmed)
        if done == progress.reached and unconfirmed == progress.pois_unconfirmed:
            return progress
        return replace(progress, pois_reached=len(done), pois_unconfirmed=unconfirmed, reached=done)
