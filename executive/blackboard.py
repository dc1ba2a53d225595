"""The shared blackboard: every key, its type, who writes it and who reads it.

All keys live at the root of py_trees' blackboard (``/telemetry`` …). The
runner writes ``telemetry`` before every tick; behaviours never read the live
telemetry store.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import py_trees

from executive.mission_items import MissionItem


@dataclass(frozen=True)
class Key:
    name: str
    type: str
    writers: str
    readers: str
    doc: str


KEYS = (
    Key("telemetry", "executive.telemetry.Snapshot", "runner (before every tick)", "every behaviour",
        "one consistent copy of the autopilot's telemetry"),
    Key("vehicle", "executive.vehicle.Vehicle", "runner (once)", "behaviours that act",
        "the only way to command the autopilot"),
    Key("mission", "MissionContext", "runner (once)", "ReadPOIs",
        "the validated mission: name, PoI source, settings"),
    Key("pois", "list[executive.pois.Poi]", "ReadPOIs", "BuildMission",
        "points of interest in flight order"),
    Key("mission_plan", "MissionPlan", "BuildMission", "UploadMission, MonitorMission, summary",
        "the items to upload and which seq is which PoI"),
    Key("upload", "UploadReport", "UploadMission", "summary",
        "how the upload went: result, items, seconds, verified, verify_s"),
    Key("transfer_progress", "tuple[int, int]", "UploadMission", "runner's JSON-lines log",
        "(items done, items total) of the transfer under way"),
    Key("progress", "Progress", "MonitorMission", "MonitorMission (after a resync), runner",
        "PoIs reached / total, highest current seq, PoIs passed unseen"),
    Key("emergency", "tuple[str, ...]", "emergency conditions", "emergency conditions, runner, log",
        "branches that fired, in order; latched for the rest of the run"),
    Key("emergency_detail", "dict[str, str]", "emergency conditions", "runner",
        "why each branch fired"),
)
KEY_NAMES = tuple(k.name for k in KEYS)


@dataclass(frozen=True)
class MissionContext:
    name: str
    pois_source: object  # executive.pois.PoiSource
    parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class MissionPlan:
    items: tuple[MissionItem, ...]
    poi_seqs: tuple[int, ...]  # seq of the NAV_WAYPOINT for PoI i
    end_seq: int  # seq of the final RTL / LAND item
    home_slot: bool  # seq 0 is the autopilot's home (ArduPilot)

    def progress(self, reached: tuple[int, ...], highest_seq: int | None) -> "Progress":
        """PoIs reached (MISSION_ITEM_REACHED seen) or passed (MISSION_CURRENT went beyond them).

        A PoI passed while no MISSION_ITEM_REACHED was heard (a link outage)
        still counts as reached, and is listed in ``pois_unconfirmed`` (1-based).
        PX4 reports a waypoint followed by DO items as reached with the seq of
        the last of those DO items, so any seq from the PoI's waypoint up to the
        next PoI (or the final item) confirms it.
        """
        seen = set(reached)
        passed = highest_seq if highest_seq is not None else -1
        done, unconfirmed = 0, []
        bounds = self.poi_seqs[1:] + (self.end_seq,)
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
    result: str
    items: int
    seconds: float | None
    verified: bool
    verify_s: float | None
    detail: str = ""


def reset() -> None:
    """Empty the blackboard (between runs and tests)."""
    py_trees.blackboard.Blackboard.clear()


def write(name: str, value) -> None:
    """Runner-side write, outside any behaviour."""
    py_trees.blackboard.Blackboard.set("/" + name, value)


def read(name: str, default=None):
    try:
        return py_trees.blackboard.Blackboard.get("/" + name)
    except KeyError:
        return default
