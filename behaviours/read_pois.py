"""ReadPOIs: put the mission's points of interest (and a mission file's own items) on the blackboard."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from executive.mission.files import MissionDocument
from executive.mission.ground_changes import GroundChange
from executive.mission.types import Poi, PoiUse
from executive.schema.counts import counted
from executive.schema.ports import Output, reads, writes
from executive.schema.yaml_source import Problems
from executive.tree.blackboard import MissionContext


class ReadPOIs(Leaf):
    """Takes the PoIs of the mission's PoI source: a file of any format of
    :mod:`executive.mission.files` (read and checked by the loader before the
    flight, so what was checked is what flies) or an inline list.

    For a mission file with ``use: mission`` it also hands on the file's own
    items, to be uploaded as they are; its PoIs are then the positions of its
    waypoints, for progress.

    Reads ``telemetry``, ``mission`` (its PoI source and the document read at load), ``ground_changes``
    (optional: the PoIs as ChangeOnGround left them, added and skipped before take-off, read instead). Writes
    ``pois`` (list of Poi, in file order), ``file_mission`` (the document with
    ``use: mission``, else None), ``pois_in_order`` (the PoIs' order is the flight's: a survey grid).

    SUCCESS: the PoIs are on the blackboard. FAILURE: the source cannot be read
    or holds no PoIs and no mission items (the feedback names the file and line).
    """

    ports = (
        reads("mission", "mission", of=MissionContext, doc="the mission, whose PoI source is read"),
        writes("pois", "pois", of=list[Poi], role=Output.POIS, doc="the PoIs read"),
        writes("file_mission", "file_mission", of=MissionDocument | None,
               doc="the file's own mission (use: mission), else None"),
        writes("in_order", "pois_in_order", of=bool, doc="the PoIs' order is the flight's (a survey grid)"),
        reads("ground", "ground_changes", of=GroundChange, doc="PoIs added or skipped before take-off, with the "
              "mission's (ChangeOnGround): read instead of the source's", optional=True),
    )

    def update(self) -> Status:
        context = self.bb.mission
        source = context.pois_source
        try:
            document = context.document or source.load()
        except Problems as exc:
            self.feedback_message = f"cannot read PoIs: {exc.errors[0]}"
            return Status.FAILURE
        own = source.use == PoiUse.MISSION and document.is_mission
        if not document.pois and not (own and document.items):
            self.feedback_message = f"no PoIs in {source.describe()}"
            return Status.FAILURE
        ground: GroundChange | None = self.optional("ground")
        pois = list(ground.pois if ground is not None and not own else document.pois)
        self.bb.pois = pois
        self.bb.file_mission = document if own else None
        self.bb.in_order = document.ordered
        what = f"{counted(len(document.items or ()), 'item')} as they are, " if own else ""
        self.feedback_message = f"{what}{counted(len(pois), 'PoI')} from {source.describe()}" + (
            f", as changed before take-off ({len(ground.record.history)} changes)" if ground is not None else "")
        return Status.SUCCESS
