"""The mission as a flight flies it: all of it, or (``--resume LOG``) the PoIs an earlier flight left."""

from __future__ import annotations

import logging
from dataclasses import replace

from executive.flight.mission_file import Mission
from executive.schema.yaml_source import Problems, SchemaError
from executive.tree.blackboard import MissionContext

log = logging.getLogger("bt_exec")


def mission_context(mission: Mission, resume: str | None) -> MissionContext:
    """The mission as the runner gets it; with ``resume`` (a flight log), less the PoIs that flight reached
    (raises Problems when the log is no flight of this mission's PoIs)."""
    from executive.mission.types import PoiUse, poi_digest
    document = mission.document
    digest = poi_digest(document.pois) if document is not None else None
    base = MissionContext(mission.name, mission.pois, dict(mission.parameters), document, pois_digest=digest,
                          geofence=mission.geofence, autopilot_fence=mission.autopilot_fence)
    if resume is None:
        return base
    from executive.flight.resume import read_reached
    reached = read_reached(resume)
    where = f"{reached.log}"
    if document is None or (mission.pois.use == PoiUse.MISSION and document.is_mission):
        raise Problems([SchemaError(f"{mission.path}", "--resume flies PoIs left out of a route: a mission "
                                                       "file flown as it is (use: mission) cannot resume")])
    if reached.mission != mission.name:
        raise Problems([SchemaError(where, f"a flight of mission {reached.mission!r}, not {mission.name!r}")])
    if reached.pois_digest != digest:
        raise Problems([SchemaError(where, f"the flight's PoIs are not {mission.name}'s PoIs now (the PoI file "
                                           f"changed since?): resume needs the same PoIs")])
    done = set(reached.done)
    numbers = tuple(n for n in range(1, len(document.pois) + 1) if n not in done)
    left = tuple(document.pois[n - 1] for n in numbers)
    log.warning("resuming after %s%s: PoI%s %s reached; flying the %d of %d left: %s", reached.log,
                "" if reached.ended else " (it has no summary: from its last progress)",
                "s" if len(done) != 1 else "", _ranges(sorted(done)) or "none", len(left), len(document.pois),
                _ranges(list(numbers)) or "none")
    return replace(base, document=replace(document, pois=left), poi_numbers=numbers,
                   done_before=tuple(sorted(done)), resumed_from=str(reached.log))


def _ranges(numbers: list[int]) -> str:
    """1, 2, 3, 5, 7, 8 -> "1-3, 5, 7-8"."""
    out: list[str] = []
    for n in numbers:
        if out and n == int(out[-1].split("-")[-1]) + 1:
            out[-1] = f"{out[-1].split('-')[0]}-{n}"
        else:
            out.append(str(n))
    return ", ".join(out)


def flight_context(mission: Mission, resume: str | None, log_given: str | None) -> MissionContext:
    """What a flight of ``mission`` flies: :func:`mission_context`, and, when its flight log (``log_given``, a
    folder) holds a flight of it that ended in the air after its mission changed, that changed mission to attach
    to (executive.flight.resume.read_changed)."""
    context = mission_context(mission, resume)
    if log_given and not resume and "{time}" not in log_given:
        from executive.flight.resume import read_changed
        changed = read_changed(log_given, mission.name)
        if changed is not None:
            log.info("the last flight of %s (%s) ended in the air after its mission changed: in the air, the "
                     "run attaches to that mission", mission.name, changed.log)
            context = replace(context, changed_in_flight=changed)
    return context
