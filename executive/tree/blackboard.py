"""The shared blackboard: every key, its type and what it holds.

All keys live at the root of py_trees' blackboard (``/telemetry`` …). The
runner writes ``telemetry`` before every tick; behaviours never read the live
telemetry store. Which leaf reads or writes a key is declared by the leaf's
key ports (``executive.schema.ports.reads/writes/updates``); a tree may remap those
to other names, and the loader checks that every key read is written by
someone, with one type.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import py_trees

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferResult
from executive.mission.pois import PoiSource

if TYPE_CHECKING:
    from executive.mission.files import MissionDocument


@dataclass(frozen=True)
class Key:
    name: str
    type: str
    doc: str
    runner_writes: bool = False  # on the blackboard before the first tick
    fixed: bool = False  # the runner reads it under this name: a tree may not remap it


KEYS = {k.name: k for k in (
    Key("telemetry", "executive.mavlink.telemetry.Snapshot", "one consistent copy of the autopilot's telemetry",
        runner_writes=True, fixed=True),
    Key("mission", "MissionContext", "the validated mission: name, PoI source, settings", runner_writes=True),
    Key("pois", "list[executive.mission.pois.Poi]", "points of interest in flight order"),
    Key("file_mission", "executive.mission.files.MissionDocument | None",
        "a mission file's own items to upload as they are (use: mission); None: build from the PoIs"),
    Key("route", "executive.mission.route.RoutePlan", "the planned order, its length and the flight it needs"),
    Key("mission_plan", "MissionPlan", "the items to upload and which seq is which PoI"),
    Key("upload", "UploadReport", "how the upload went: result, items, seconds, verified, verify_s"),
    Key("in_flight_at_start", "bool", "the vehicle was armed when the executive started (a restart in the air): "
        "nothing is uploaded or armed, the mission on board is attached to if it is this one"),
    Key("transfer_progress", "tuple[int, int]", "(items done, items total) of the transfer under way"),
    Key("progress", "Progress", "PoIs reached / total, highest current seq, PoIs passed unseen"),
    Key("emergency", "tuple[str, ...]", "emergency branches that fired, in order; latched for the run",
        runner_writes=True, fixed=True),
    Key("emergency_detail", "dict[str, str]", "why each branch fired", runner_writes=True, fixed=True),
)}


class Emergency(str, enum.Enum):
    """The emergency branches, by the name that ``emergency`` holds and the summary reports."""

    LINK_LOST = "link_lost"
    PILOT_OVERRIDE = "pilot_override"
    BATTERY_CRITICAL = "battery_critical"
    BATTERY_LOW = "battery_low"
    GEOFENCE = "geofence"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class MissionContext:
    name: str
    pois_source: PoiSource
    parameters: dict[str, Any] = field(default_factory=dict)
    document: "MissionDocument | None" = None  # the PoI file as the loader read and checked it


@dataclass(frozen=True)
class MissionPlan:
    items: tuple[MissionItem, ...]
    poi_seqs: tuple[int, ...]  # seq of the NAV_WAYPOINT for PoI i
    end_seq: int  # seq of the final item (RTL / LAND for a built mission)
    home_slot: bool  # seq 0 is the autopilot's home (ArduPilot)
    lands: bool = True  # the final item puts the vehicle on the ground (RTL, LAND); else it holds there

    def progress(self, reached: tuple[int, ...], highest_seq: int | None) -> "Progress":
        """PoIs reached (MISSION_ITEM_REACHED seen) or passed (MISSION_CURRENT went beyond them).

        A PoI passed while no MISSION_ITEM_REACHED was heard (a link outage)
        still counts as reached, and is listed in ``pois_unconfirmed`` (1-based).
        PX4 reports a waypoint followed by DO items as reached with the seq of
        the last of those DO items, and the last item before its RTL item with
        the RTL's seq (../shared/px4-sitl/README.md), so any seq from the PoI's
        waypoint up to the next PoI (or up to and including the final item)
        confirms it.
        """
        seen = set(reached)
        passed = highest_seq if highest_seq is not None else -1
        done, unconfirmed = 0, []
        bounds = self.poi_seqs[1:] + (self.end_seq + 1,)
        for number, (seq, after) in enumerate(zip(self.poi_seqs, bounds), start=1):
            if any(s in seen for s in range(seq, after)):
                done += 1
            elif passed > seq:
                done += 1
                unconfirmed.append(number)
        return Progress(done, len(self.poi_seqs), highest_seq, tuple(unconfirmed))


@dataclass(frozen=True)
class Progress:
    pois_reached: int
    pois_total: int
    current_seq: int | None  # the highest MISSION_CURRENT seen while the mission flew
    pois_unconfirmed: tuple[int, ...] = ()  # passed, but their MISSION_ITEM_REACHED never arrived


@dataclass(frozen=True)
class UploadReport:
    result: TransferResult | None
    items: int
    seconds: float | None
    verified: bool
    verify_s: float | None
    detail: str = ""


def reset() -> None:
    """Empty the blackboard (between runs and tests)."""
    py_trees.blackboard.Blackboard.clear()


def write(name: str, value: Any) -> None:
    """Runner-side write, outside any behaviour."""
    py_trees.blackboard.Blackboard.set("/" + name, value)


def read(name: str, default: Any = None) -> Any:
    try:
        return py_trees.blackboard.Blackboard.get("/" + name)
    except KeyError:
        return default
