"""The fence and rally points of ``bt-exec upload`` and ``bt-exec download``: the mission protocol with
mission_type FENCE and RALLY, each list uploaded and read back, or downloaded into shapes and points."""

from __future__ import annotations

import time
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.cli.connection import finished
from executive.mavlink.mission_transfer import TransferResult, TransferTimeouts
from executive.mission.fence import FenceShape, Geofence, RallyPoint
from executive.mission.files import MissionDocument, SourceItem, read_mission_file
from executive.vehicle.mavlink_vehicle import Vehicle
from executive.vehicle.upload_and_verify import UploadAndVerify

FENCE, RALLY = mavlink.MAV_MISSION_TYPE_FENCE, mavlink.MAV_MISSION_TYPE_RALLY


def fence_to_upload(source: Any, fence_file: str | None, rally_file: str | None) -> Geofence:
    """What goes up with the mission: a mission YAML's one fence (its zones, its PoI file's, its rally points),
    or the fence and rally points a PoI or mission file holds; ``--fence`` / ``--rally`` files instead of those
    (raises Problems for a file that cannot be read)."""
    from executive.flight.mission_file import Mission
    if isinstance(source, Mission):
        shapes, rally = source.geofence.shapes, source.geofence.rally
    else:
        shapes, rally = _of_document(source)
    if fence_file is not None:
        shapes, _ = _of_document(read_mission_file(fence_file))
    if rally_file is not None:
        _, rally = _of_document(read_mission_file(rally_file))
    return Geofence(tuple(shapes), rally=tuple(rally))


def _of_document(doc: MissionDocument) -> tuple[tuple[FenceShape, ...], tuple[RallyPoint, ...]]:
    return doc.fence, tuple(RallyPoint(r.lat, r.lon, r.alt, r.where) for r in doc.rally)


def upload_fence(vehicle: Vehicle, fence: Geofence, timeouts: TransferTimeouts, verify: bool) -> dict[str, Any]:
    """Each list (none is sent when both are empty) uploaded and read back: {"fence": {...}, "rally": {...}}."""
    out: dict[str, Any] = {}
    if not fence.shapes and not fence.rally:
        return out
    for name, mission_type, items in (("fence", FENCE, fence.fence_items()), ("rally", RALLY, fence.rally_items())):
        policy = UploadAndVerify(vehicle, items, timeouts, verify, mission_type)
        while (outcome := policy.poll()) is None:
            time.sleep(0.005)
        report = outcome.report
        assert report is not None
        entry: dict[str, Any] = {"result": str(report.result), "items": len(items), "verified": report.verified}
        if outcome.verify_error or not outcome.ok:
            entry["detail"] = outcome.verify_error or outcome.message
        out[name] = entry
    return out


def download_fence(vehicle: Vehicle) -> tuple[tuple[FenceShape, ...], tuple[SourceItem, ...], list[str]]:
    """The fence shapes and rally points on board, and what could not be read (an autopilot without them)."""
    from executive.mission.files.wpl import fence_from_rows
    notes: list[str] = []
    lists: dict[int, list[SourceItem]] = {}
    for name, mission_type in (("fence", FENCE), ("rally points", RALLY)):
        down = finished(vehicle.download_mission(mission_type=mission_type))
        if down.ok:
            lists[mission_type] = [SourceItem.from_mission_item(it) for it in down.items]
        else:
            notes.append(f"{name} not read: {down.outcome}" + (" (the autopilot keeps none)"
                                                               if down.outcome is TransferResult.UNSUPPORTED else ""))
    shapes, fence_notes = fence_from_rows(lists.get(FENCE, []))
    return tuple(shapes), tuple(lists.get(RALLY, [])), notes + fence_notes
