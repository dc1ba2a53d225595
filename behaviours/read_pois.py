"""ReadPOIs: read the mission's points of interest onto the blackboard."""

from __future__ import annotations

from behaviours.base import Leaf, Status
from executive.ports import reads, writes
from executive.yaml_source import Problems


class ReadPOIs(Leaf):
    """Reads the PoIs named by the mission (a ``.poi`` file or an inline list).

    Reads ``telemetry``, ``mission`` (its PoI source). Writes ``pois`` (list of Poi, in file order).

    SUCCESS: at least one PoI read. FAILURE: the source cannot be read or holds none
    (the feedback names the file and byte offset).
    """

    ports = (
        reads("mission", "mission", "the mission, whose PoI source is read"),
        writes("pois", "pois", "the PoIs read"),
    )

    def update(self) -> Status:
        source = self.bb.mission.pois_source
        try:
            pois = source.read()
        except Problems as exc:
            self.feedback_message = f"cannot read PoIs: {exc.errors[0]}"
            return Status.FAILURE
        if not pois:
            self.feedback_message = f"no PoIs in {source.describe()}"
            return Status.FAILURE
        self.bb.pois = pois
        self.feedback_message = f"{len(pois)} PoIs from {source.describe()}"
        return Status.SUCCESS
