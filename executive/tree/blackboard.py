"""The shared blackboard: the mission's context, and the runner's reads and writes at its root. The keys the runner
provides and the emergencies are :mod:`executive.tree.runner_keys` (also named here), which a tree is checked
against without loading this module.

All keys live at the root of py_trees' blackboard (``/telemetry`` …). The runner writes ``telemetry`` before
every tick; behaviours never read the live telemetry store. Which leaf reads or writes a key, and the type of
what it holds, is declared by the leaf's key ports (``reads("plan", "mission_plan", of=MissionPlan)`` in
:mod:`executive.schema.ports`), so a new leaf needs no entry here; a tree may remap those to other names, and
the loader checks that every key read is written by someone, with one type.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import py_trees

from executive.mission.fence import AutopilotFence, Geofence
from executive.mission.pois import PoiSource
from executive.tree.runner_keys import KEYS as KEYS
from executive.tree.runner_keys import Emergency as Emergency
from executive.tree.runner_keys import Key as Key

if TYPE_CHECKING:
    from executive.mission.files import MissionDocument


@dataclass(frozen=True)
class MissionContext:
    name: str
    pois_source: PoiSource
    parameters: dict[str, Any] = field(default_factory=dict)
    document: MissionDocument | None = None  # the PoI file as the loader read and checked it
    # A resumed flight (bt-exec run --resume LOG): the PoIs' numbers as the file has them (document.pois holds
    # only those left), and the numbers an earlier flight reached.
    poi_numbers: tuple[int, ...] | None = None
    done_before: tuple[int, ...] = ()
    resumed_from: str | None = None
    pois_digest: str | None = None  # of the file's PoIs (executive.mission.types.poi_digest): what a resume checks
    geofence: Geofence = field(default_factory=Geofence)  # one fence for the guard and the autopilot
    autopilot_fence: AutopilotFence = AutopilotFence.ENABLE
    # The mission as its last change in flight left it, from the flight log of a run killed in the air
    # (executive.mission.changes.ChangedFlight): a restart in the air attaches to it.
    changed_in_flight: Any = None


def reset() -> None:
    """Empty the blackboard (between runs and tests)."""
    py_trees.blackboard.Blackboard.clear()


def write(name: str, value: Any) -> None:
    """Runner-side write of a key at the root, outside any behaviour (what ``Blackboard.set`` does for a name
    without dots, less its parsing of the name and a new ``KeyMetaData`` on every call)."""
    board, key = py_trees.blackboard.Blackboard, "/" + name
    board.storage[key] = value
    if key not in board.metadata:
        board.metadata[key] = py_trees.blackboard.KeyMetaData()


def read(name: str, default: Any = None) -> Any:
    """Runner-side read of a key at the root (what ``Blackboard.get`` gives for a name without dots)."""
    return py_trees.blackboard.Blackboard.storage.get("/" + name, default)
