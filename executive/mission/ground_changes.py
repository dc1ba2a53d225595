"""Missions that change on the ground, before they fly: PoIs added or skipped through the onboard API while the
vehicle waits (for its autopilot, for the fleet's release, for its turn to take off).

Before the route is planned, the change joins the mission's own PoIs (:func:`before_plan`): PlanRoute and
BuildMission then plan and build the mission with it, as if the file had held it. After the plan is built (and
uploaded), it is planned again as a change in flight is (executive.mission.changes.replan) from the take-off
point, and uploaded again before the start (the ChangeOnGround leaf). Both hold the change to the same checks as
a change in flight, with the full pack: the mission's fence and the charge less PlanRoute's reserve, by
PlanRoute's own estimate.

PoIs keep the numbers a flight gives them: the file's, and for an added PoI the next after the highest so far.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

from executive.mission.changes import ChangeRecord, MissionChanges, initial, rest_of_flight
from executive.mission.fence import Geofence
from executive.mission.limits import Limits, first_problem
from executive.mission.route.estimate import RouteParameters, battery_shortfall
from executive.mission.route.solver import RoutePlan
from executive.mission.types import MissionPlan, Poi
from executive.schema.counts import counted


@dataclasses.dataclass(frozen=True)
class GroundChange:
    """The mission's PoIs after a change on the ground, before its route is planned."""

    pois: tuple[Poi, ...]  # those to fly, the file's kept in its order, then those added
    numbers: tuple[int, ...]  # each one's number for the flight
    record: MissionChanges  # what changed on the ground (ids, pois: as ``numbers``, ``pois``)


def before_plan(pois: Sequence[Poi], numbers: Sequence[int] | None, record: MissionChanges | None, *,
                add: Sequence[Poi] = (), skip: int | None = None, start: tuple[float, float],
                home: tuple[float, float] | None, params: RouteParameters, charge_pct: float | None,
                fence: Geofence | None = None, max_added: int = 0, keep_order: bool = False, ordered: bool = False,
                why: str = "") -> GroundChange:
    """``pois`` (numbered ``numbers``, default 1, 2, ...; ``record``: the changes on the ground so far) with
    ``add`` added and ``skip`` left out. ValueError says why not, as a change in flight says it: a PoI unknown or
    skipped already, too many added, an added PoI outside the mission's limits (its fence, ``max_distance_m``
    of ``home``), no PoI left, or the whole route, planned from ``start`` as PlanRoute plans it, needing more of
    the pack than ``charge_pct`` less PlanRoute's reserve."""
    own = list(numbers) if numbers is not None else list(range(1, len(pois) + 1))
    before = record or MissionChanges(tuple(own), pois=tuple(pois))
    kept = list(zip(own, pois))
    if skip is not None:
        if skip in before.skipped:
            raise ValueError(f"PoI {skip} is skipped already")
        if skip not in own:
            raise ValueError(f"no PoI {skip} in this mission (its PoIs: {', '.join(map(str, own)) or 'none'})")
        kept = [(n, p) for n, p in kept if n != skip]
    if add and len(before.added) + len(add) > max_added:
        raise ValueError(f"at most {counted(max_added, 'PoI')} may be added in a flight (max_added_pois); "
                         f"{len(before.added)} added already")
    highest = max([*own, *before.skipped, *before.added, 0])
    new = list(range(highest + 1, highest + 1 + len(add)))
    if add:
        outside = first_problem(add, Limits.of(fence or Geofence(), params.altitude_m, params.max_distance_m),
                                home or start, new, located=False)
        if outside:
            raise ValueError(outside)
    if not kept and not add:
        raise ValueError("no PoI would be left to fly")
    zones = fence.shapes if fence is not None else ()
    landings = [(r.lat, r.lon) for r in fence.rally] if fence is not None else []
    _, _, route = rest_of_flight([p for _, p in kept], add, start, params, keep_order=keep_order, ordered=ordered,
                                 zones=zones, home=home or start, landings=landings)
    if charge_pct is not None:
        short = battery_shortfall(route, charge_pct, params.battery_reserve_pct)
        if short:
            raise ValueError(short)
    after = [*kept, *zip(new, add)]
    history = ChangeRecord(0.0, why, 0, 0, len(after), 0)
    changed = MissionChanges(tuple(n for n, _ in after), (), before.added + tuple(new),
                             before.skipped + ((skip,) if skip is not None else ()), before.history + (history,),
                             tuple(p for _, p in after), before.refused)
    return GroundChange(tuple(p for _, p in after), tuple(n for n, _ in after), changed)


def on_the_ground(plan: MissionPlan, pois: Sequence[Poi], route: RoutePlan | None, mission: Any,
                  ground: GroundChange | None) -> MissionChanges:
    """The flight's first record of its changes (executive.mission.changes.initial), numbered as the flight numbers
    its PoIs (``ground``'s numbers where its PoIs changed on the ground, else the ``mission``'s, a resumed
    flight's), with what changed on the ground: the PoIs added and skipped, the history, those refused."""
    numbers = ground.numbers if ground is not None else getattr(mission, "poi_numbers", None)
    changes = initial(plan, pois, route, numbers)
    if ground is None:
        return changes
    g = ground.record
    return dataclasses.replace(changes, added=g.added, skipped=g.skipped, history=g.history, refused=g.refused)
