"""Missions that change in flight: the rest of the route planned again from where the vehicle is, with PoIs added
or one skipped, and a record of each change that keeps every PoI accounted for once.

A PoI keeps one number for the whole flight, as the summary numbers them: the file's (a resumed flight's
numbers included), and for an added PoI the next after the highest so far. ``MissionChanges.ids`` says which
PoI each waypoint of the plan now flying is, in flight order; ``done`` holds those reached under earlier plans.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from executive.autopilots.identity import Autopilot
from executive.mission.builder import BuildParameters, build_mission
from executive.mission.fence import Geofence
from executive.mission.limits import Limits, first_problem
from executive.mission.progress import Progress
from executive.mission.route.estimate import RouteParameters, battery_shortfall, plan_pois
from executive.mission.route.solver import RoutePlan
from executive.mission.types import MissionPlan, Poi
from executive.schema.counts import counted

OBSERVED_AFTER_S = 20.0  # flown this long (and OBSERVED_MIN_PCT used) before the pack's own rate is trusted
OBSERVED_MIN_PCT = 2.0
BATTERY_LOW_MARGIN_PCT = 5.0


@dataclass(frozen=True)
class ChangeRecord:
    """One change of the mission in flight: when (seconds since the first), why, and the plans' sizes."""

    at_s: float
    why: str  # "request 3: add 2 PoIs"
    items_before: int
    items_after: int
    pois_left: int  # PoIs the new plan flies
    first_seq: int  # where the vehicle was sent on in the new plan


@dataclass(frozen=True)
class MissionChanges:
    """Every change of this flight's mission, and who each PoI of the plan now flying is."""

    ids: tuple[int, ...]  # the PoI number of each PoI waypoint of the plan flying, in flight order
    done: tuple[int, ...] = ()  # PoIs reached under earlier plans of this flight
    added: tuple[int, ...] = ()
    skipped: tuple[int, ...] = ()
    history: tuple[ChangeRecord, ...] = ()
    pois: tuple[Poi, ...] = ()  # the PoIs of the plan flying, in flight order (those of ids)
    refused: tuple[Poi, ...] = ()  # PoIs asked for and refused (the charge left, the limit): never flown

    def reached(self, progress: Progress | None) -> set[int]:
        """Every PoI reached in this flight so far: under earlier plans, and under this one (its progress)."""
        now = {self.ids[k - 1] for k in (progress.reached if progress else ()) if 0 < k <= len(self.ids)}
        return set(self.done) | now

    @property
    def pois_total(self) -> int:
        """This flight's PoIs, as its summary counts them: those of the plan flying, those reached under earlier
        plans, and those skipped."""
        return len(set(self.ids) | set(self.done)) + len(self.skipped)

    def reached_numbers(self, flight_numbers: Sequence[int]) -> set[int]:
        """The PoIs reached: under earlier plans, and those of the plan flying at ``flight_numbers`` (1-based)."""
        return set(self.done) | {self.ids[k - 1] for k in flight_numbers if 0 < k <= len(self.ids)}

    def summary(self) -> dict[str, Any]:
        return {"changes": len(self.history), "added": list(self.added), "skipped": list(self.skipped),
                "flying": list(self.ids), "history": [dataclasses.asdict(r) for r in self.history],
                "refused": [{"lat": p.lat, "lon": p.lon, "name": p.name} for p in self.refused]}


def initial(plan: MissionPlan, pois: Sequence[Poi], route: RoutePlan | None,
            numbers: Sequence[int] | None) -> MissionChanges:
    """The record before any change: the plan's PoIs in flight order, numbered as the summary numbers them.
    ``pois`` are in flight order already (PlanRoute's ``pois``, the plan's waypoints); ``route.order`` says which
    PoI as read each one is. Taking them through the order again paired a PoI's number with another's place (a
    fleet campaign's vehicle counted PoIs it never flew as reached, seed 7, mission 10)."""
    order = list(route.order) if route is not None else list(range(len(plan.poi_seqs)))
    ids = tuple(int(numbers[i]) if numbers is not None and i < len(numbers) else i + 1 for i in order)
    return MissionChanges(ids, pois=tuple(pois[:len(ids)]))


@dataclass(frozen=True)
class Replanned:
    plan: MissionPlan
    route: RoutePlan
    changes: MissionChanges
    first_seq: int  # the item the vehicle goes on to (the first waypoint of the new plan after take-off)


def replan(changes: MissionChanges, plan: MissionPlan, progress: Progress | None, *, add: Sequence[Poi] = (),
           skip: int | None = None, position: tuple[float, float], home: tuple[float, float],
           autopilot: Autopilot | None, charge_pct: float | None, zones: Sequence[Any] = (),
           landings: Sequence[tuple[float, float]] = (), max_added: int = 0, why: str = "", at_s: float = 0.0,
           route_parameters: RouteParameters | None = None, fence: Geofence | None = None,
           keep_order: bool = False, ordered: bool = False) -> Replanned:
    """The plan that flies the PoIs not yet reached (less ``skip``) and ``add``, from ``position``, ending as the
    mission ends. ``keep_order``: the PoIs left are flown in the order they are flying (a survey's, whose
    camera triggers follow its transects); ``ordered``: ``add`` is flown in its own order, one after the other,
    after the PoIs left (a survey's transects handed over). ValueError says why it cannot: a PoI unknown or
    reached, too many added, an added PoI outside the mission's ``fence`` (its ceiling, its radius from ``home``,
    its zones: the reason ``bt-exec check`` gives, executive.mission.limits), no charge for it (never for a
    skip alone: it only shortens the flight)."""
    build = plan.built_with
    if not isinstance(build, BuildParameters):
        raise ValueError("this mission is flown as its file has it: it cannot be planned again in flight")
    params = route_parameters
    if params is None:
        raise ValueError("this mission's route was not planned by bt-exec: it cannot be planned again in flight")
    reached = changes.reached(progress)
    left = [(pid, poi) for pid, poi in zip(changes.ids, changes.pois) if pid not in reached]
    if skip is not None:
        if skip in reached:
            raise ValueError(f"PoI {skip} is reached already")
        if skip in changes.skipped:
            raise ValueError(f"PoI {skip} is skipped already")
        if skip not in {pid for pid, _ in left}:
            names = ", ".join(str(p) for p, _ in left) or "none"
            raise ValueError(f"no PoI {skip} in this flight (PoIs left: {names})")
        left = [(pid, poi) for pid, poi in left if pid != skip]
    if add and len(changes.added) + len(add) > max_added:
        raise ValueError(f"at most {counted(max_added, 'PoI')} may be added in a flight (max_added_pois); "
                         f"{len(changes.added)} added already")
    highest = max([*changes.ids, *changes.done, *changes.skipped, *changes.added, 0])
    new_ids = list(range(highest + 1, highest + 1 + len(add)))
    if add and fence is not None:
        outside = first_problem(add, Limits.of(fence, build.altitude_m, params.max_distance_m), home, new_ids,
                                located=False)
        if outside:
            raise ValueError(outside)
    candidates = left + list(zip(new_ids, add))
    if not candidates:
        raise ValueError("no PoI would be left to fly: abort the mission instead")
    order, flown, route = rest_of_flight([poi for _, poi in left], add, position, params, keep_order=keep_order,
                                         ordered=ordered, zones=zones, home=home, landings=landings)
    shortfall = in_flight_shortfall(route, charge_pct, params)
    # A skip alone only takes work off: refused for the charge, the vehicle flies more than it would (seed 7,
    # fleet mission 173: bravo, short of charge for a band handed to it, refused to skip the PoIs its owner, heard
    # again, flew on, and both flew that band). BatteryLow brings it home either way.
    if shortfall and (add or skip is None):
        raise ValueError(shortfall)
    ids = tuple(candidates[i][0] for i in order)
    new_plan = build_mission(flown, build, autopilot, position, home, route.detours)
    first = new_plan.detour_seqs[0] if new_plan.detour_seqs and new_plan.detour_seqs[0] < new_plan.poi_seqs[0] \
        else new_plan.poi_seqs[0]
    record = ChangeRecord(round(at_s, 3), why, len(plan.items), len(new_plan.items), len(ids), first)
    new_changes = MissionChanges(ids, tuple(sorted(reached)), changes.added + tuple(new_ids),
                                 changes.skipped + ((skip,) if skip is not None else ()),
                                 changes.history + (record,), tuple(flown), changes.refused)
    return Replanned(new_plan, route, new_changes, first)


def load_planner() -> None:
    """Import now what planning the rest of a flight plans with (numpy, pyproj and the route's solver): the
    first change in flight otherwise imports them inside its tick, which then holds the tree, its emergencies
    too, for 0.4 s (quiet) to 2 s (a loaded machine)."""
    import numpy  # noqa: F401
    import pyproj  # noqa: F401

    import executive.mission.route.local_search
    import executive.mission.route.planar  # noqa: F401


def rest_of_flight(left: Sequence[Poi], add: Sequence[Poi], position: tuple[float, float], params: RouteParameters,
                   *, keep_order: bool = False, ordered: bool = False, zones: Sequence[Any] = (),
                   home: tuple[float, float] | None = None,
                   landings: Sequence[tuple[float, float]] = ()) -> tuple[list[int], list[Poi], RoutePlan]:
    """The rest of a flight with ``add`` added to the PoIs ``left``, as its in-flight change plans it (PlanRoute's
    planner and estimate from ``position``): the order (indices into ``left + add``), those PoIs in it, and the
    route with its estimated flight. ``keep_order``, ``ordered``: as :func:`replan`. A fleet's re-allocation asks
    this very function what each survivor's own check will answer (executive.fleet.allocation)."""
    left_at = list(range(len(left)))
    if ordered and not keep_order and len(left) > 1:  # the PoIs left in their shortest order, the block after them
        _, own = plan_pois(list(left), position, params, zones=zones, home=home)
        left_at = list(own.order)
    candidates = [*left_at, *range(len(left), len(left) + len(add))]
    pois = [[*left, *add][i] for i in candidates]
    flown, route = plan_pois(pois, position, params, keep_order=ordered or keep_order, zones=zones, home=home,
                             landings=landings, on_run=True)  # from where the vehicle is: mid-run, maybe
    return [candidates[i] for i in route.order], flown, route


def in_flight_shortfall(route: RoutePlan, charge_pct: float | None, params: RouteParameters) -> str | None:
    """Why the charge now less the reserve cannot fly the rest of the flight (``route``, by
    :func:`rest_of_flight`), as an in-flight change is refused; None: it can (or the charge is unknown)."""
    if charge_pct is None:
        return None
    shortfall = battery_shortfall(route, charge_pct, params.battery_reserve_pct)
    return shortfall.replace("the route needs", "the rest of the route would need") if shortfall else None


def flown_parameters(planned: RouteParameters, flown_s: float, used_pct: float,
                     battery_low_pct: float) -> RouteParameters:
    """A route's parameters as its flight has shown them, for a change in flight (ChangeMission): the endurance the
    pack has given so far where it is shorter than the planned one (after OBSERVED_AFTER_S flown and
    OBSERVED_MIN_PCT used), and a reserve that ends the flight BATTERY_LOW_MARGIN_PCT above BatteryLow's threshold,
    so that a change that fits never sends the vehicle home on a low battery at the end. A fleet's re-allocation
    plans each survivor with these (executive.fleet.coordinator)."""
    endurance_min = planned.endurance_min
    if flown_s >= OBSERVED_AFTER_S and used_pct >= OBSERVED_MIN_PCT:
        endurance_min = min(endurance_min, flown_s * 100.0 / used_pct / 60.0)
    reserve = max(planned.battery_reserve_pct, battery_low_pct + BATTERY_LOW_MARGIN_PCT)
    return dataclasses.replace(planned, endurance_min=endurance_min, battery_reserve_pct=reserve)


@dataclass(frozen=True)
class ChangedFlight:
    """A flight's mission as its last change left it, read back from its flight log (a restart in the air)."""

    plan: MissionPlan
    changes: MissionChanges
    route: RoutePlan
    log: str = ""


def _tuples(value: Any) -> Any:
    return tuple(_tuples(v) for v in value) if isinstance(value, list) else value


def changed_from_log(plan: dict[str, Any], changes: dict[str, Any], route: dict[str, Any],
                     log: str = "") -> ChangedFlight:
    """The flight log's JSON of ``mission_plan``, ``mission_changes`` and ``route`` (executive.tree.flight_log's
    jsonable) as the values again; KeyError or TypeError for a log that does not hold them whole."""
    from executive.mavlink.mission_items import MissionItem
    built = plan.get("built_with")
    # The log writes a NaN (PX4's "keep the yaw") as null.
    fields: list[dict[str, Any]] = [{k: (math.nan if v is None else v) for k, v in it.items()} for it in plan["items"]]
    items = tuple(MissionItem(**f) for f in fields)
    new_plan = MissionPlan(items, tuple(plan["poi_seqs"]),
                           int(plan["end_seq"]), bool(plan["home_slot"]), bool(plan.get("lands", True)),
                           tuple(plan.get("detour_seqs") or ()), BuildParameters(**built) if built else None,
                           tuple(plan.get("transit_seqs") or ()))
    history = tuple(ChangeRecord(**h) for h in changes.get("history") or ())
    record = MissionChanges(tuple(changes["ids"]), tuple(changes.get("done") or ()), tuple(changes.get("added") or ()),
                            tuple(changes.get("skipped") or ()), history,
                            tuple(Poi(**{k: v for k, v in p.items() if k != "where"}, where="flight log")
                                  for p in changes.get("pois") or ()),
                            tuple(Poi(**{k: v for k, v in p.items() if k != "where"}, where="flight log")
                                  for p in changes.get("refused") or ()))
    params = route.get("parameters")
    new_route = RoutePlan(tuple(route["order"]), float(route["length_m"]), bool(route["closed"]), str(route["method"]),
                          float(route.get("flight_time_s") or 0.0), route.get("battery_needed_pct"),
                          _tuples(route.get("detours") or []), route.get("farthest_return_m"),
                          RouteParameters(**params) if params else None)
    return ChangedFlight(new_plan, record, new_route, log)
