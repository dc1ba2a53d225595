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
    Key("pois", "list[executive.mission.types.Poi]", "points of interest in flight order"),
    Key("file_mission", "executive.mission.files.MissionDocument | None",
        "a mission file's own items to upload as they are (use: mission); None: build from the PoIs"),
    Key("route", "executive.mission.route.solver.RoutePlan", "the planned order, its length and the flight it needs"),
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
