"""The work split over the vehicles: multi-depot routing, each route within its own pack, by OR-Tools.

Each vehicle starts where it is (its home before take-off) and, for ``end: rtl``, lands at its own home. A route's
flight time is PlanRoute's estimate (executive.mission.route.estimate.estimate_flight_s: the take-off climb, each
leg at cruise speed or the climb it needs, the holds, the return leg and the descent), decomposed over the arcs of
the routing model, and it is held to PlanRoute's rule (battery_shortfall): the route's share of the pack at most
the charge less the reserve. The solver's answer is then estimated again by that very function.

Solver: OR-Tools' routing library (``pip install 'bt-exec[fleet]'``), imported only here, only when planning: a
time dimension with each vehicle's own transits and, as its capacity, what its pack allows; ``makespan`` minimises
that dimension's global span (the last landing), ``distance`` the metres flown. PoIs are optional nodes with a
penalty far above any flight, so that work no pack can take is left out and said, not a failed solve.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

from executive.mission.limits import Limits, poi_problems
from executive.mission.route.estimate import (
    FlightModel,
    RouteParameters,
    Stop,
    estimate_flight_s,
    route_stops,
)
from executive.mission.route.flown import LAYER_TOLERANCE_M
from executive.mission.types import Poi
from executive.schema.clock import monotonic, stepped

OBJECTIVES = ("makespan", "distance")
MS = 1000  # the routing model's time unit: milliseconds, each arc rounded up (so no route is estimated short)
SPAN_WEIGHT = 100  # makespan: the last landing, before the total flying (the arcs' cost)
TOUR_SHARE = 0.3  # of the time limit, for the first tour's kicks (bench/fleet.py: 100 PoIs over 3, 5 % better)
TOUR_KICKS = 50  # kicks between two looks at the clock
BALANCE_SHARE = 0.2  # of what is left then, at most, for evening out the first routes (tour_split.balanced)
# On the stepped clock (a fleet flown in one process, executive.campaign.stepped_fleet) no search may end by the
# machine's clock, or the same fleet would not fly the same: the tour takes this many rounds of kicks, the search stops
# after this many solutions, and its time limit only bounds one that never finds them.
STEPPED_TOUR_ROUNDS = 2
# One: the search's first routes (the tour cut into stretches); on the 268-point survey over 10 vehicles more
# solutions cost 1.3 s of CPU each (10 took 5 s) and shortened the makespan by nothing.
STEPPED_SOLUTIONS = 1
STEPPED_SAFETY_S = 600  # a search that has not found them by then is cut short all the same


@dataclass(frozen=True)
class VehicleStart:
    """A vehicle as the allocation sees it: where it is, where it lands, its pack and how it flies."""

    name: str
    lat: float
    lon: float  # where it is now (its home before take-off)
    home: tuple[float, float]  # where it lands (end: rtl): its own home
    model: FlightModel  # executive.mission.route.estimate.FlightModel, from its parameters
    charge_pct: float = 100.0  # its charge now
    reserve_pct: float = 20.0  # what must remain on landing (as PlanRoute's feasibility check)
    altitude_m: float = 30.0  # its layer's altitude: PoIs without their own altitude are flown there
    # Re-planning in flight. The estimate still counts a climb from the ground: the vehicle's own check of an
    # in-flight change (executive.mission.changes.replan) does, and the allocation must be what it accepts.
    airborne: bool = False
    closed: bool = True  # end: rtl (back to its home); False: end: land, at its last PoI
    hold_s: float = 0.0  # the hover at a PoI that says none
    keep: tuple[Poi, ...] = ()  # PoIs it flies already (in flight): they stay its own and count against its pack
    # Where its own mission lets it fly (FleetVehicle.limits(): its max_distance_m from its home, its ceiling,
    # the fence's zones), as its loader, PlanRoute and the API's add PoIs hold a PoI to them; None: anywhere.
    limits: Limits | None = None
    # What it plans with (PlanRoute's parameters; in flight, as its ChangeMission has them: the endurance its pack
    # has shown, its reserve above BatteryLow's, executive.mission.changes.flown_parameters). In flight every route
    # is held to its own check of the change, asked of the very function it calls (``refusal``).
    route: RouteParameters | None = None
    keep_order: bool = False  # in flight: its own PoIs flown in their order (a survey's), added ones after them
    transit_layer: bool = False  # every leg on its layer, down to a PoI only over it (BuildMission's)

    @classmethod
    def planned(cls, name: str, position: tuple[float, float], home: tuple[float, float], route: RouteParameters,
                charge_pct: float = 100.0, airborne: bool = False, keep: Sequence[Poi] = (),
                limits: Limits | None = None) -> VehicleStart:
        """From what its PlanRoute plans with (FleetVehicle.route_parameters(); in flight, as its ChangeMission
        has them) and its mission's limits."""
        return cls(name, position[0], position[1], home, route.model, charge_pct, route.battery_reserve_pct,
                   route.altitude_m, airborne, route.end == "rtl", route.hold_s, tuple(keep), limits, route,
                   route.method == "as-given", route.transit_layer)

    def refusal(self, added: Sequence[Poi], ordered: bool = False) -> str | None:
        """In flight: why its own check of the change (executive.mission.changes: the rest of the flight, its kept
        PoIs and ``added``, planned and estimated from where it is, against its charge less its reserve) refuses
        ``added``, as the vehicle will say it; None: it takes them (or it is not in flight). ``ordered``: sent as
        a survey's points, flown in their order after its own (the API's add PoIs ``ordered``)."""
        if not self.airborne or self.route is None or not added:
            return None
        from executive.mission.changes import in_flight_shortfall, rest_of_flight
        fence = self.limits.fence if self.limits is not None else None
        try:
            _, _, plan = rest_of_flight(self.keep, added, (self.lat, self.lon), self.route,
                                        keep_order=self.keep_order, ordered=ordered,
                                        zones=fence.shapes if fence is not None else (), home=self.home,
                                        landings=[(r.lat, r.lon) for r in fence.rally] if fence is not None else ())
        except ValueError as exc:  # no clear leg around its fence's zones
            return str(exc)
        return in_flight_shortfall(plan, self.charge_pct, self.route)

    def refuses(self, poi: Poi, number: int) -> str | None:
        """Why its mission's limits keep it from PoI ``number`` (1-based), as its own check says it, or None."""
        if self.limits is None:
            return None
        problems = poi_problems(poi, number, self.limits, self.home)
        return problems[0] if problems else None

    @property
    def budget_s(self) -> float:
        """The flight its pack allows now: PlanRoute's rule, needed % <= charge % - reserve %."""
        return max(0.0, (self.charge_pct - self.reserve_pct) / 100.0 * self.model.endurance_s)

    def stop(self, poi: Poi) -> Stop:
        return Stop(poi.lat, poi.lon, poi.alt if poi.alt is not None else self.altitude_m,
                    poi.hold_s if poi.hold_s is not None else self.hold_s)

    def flight_s(self, pois: Sequence[Poi]) -> float:
        """PlanRoute's estimate of flying ``pois`` in this order from where it is (and back to its home)."""
        stops = route_stops(pois, self.altitude_m, self.hold_s, self.transit_layer, closed=self.closed)
        if self.closed and stops and (self.lat, self.lon) != self.home:
            # The estimate's closing leg goes back to the start; in flight, home is elsewhere: its leg, at the
            # last stop's altitude (as the closing leg is flown), then the same descent.
            stops.append(Stop(self.home[0], self.home[1], stops[-1].alt_m))
            return estimate_flight_s((self.lat, self.lon), stops, False, self.model)
        return estimate_flight_s((self.lat, self.lon), stops, self.closed, self.model)


@dataclass(frozen=True)
class Allocation:
    routes: dict[str, tuple[int, ...]]  # vehicle name -> indices into `pois`, in flight order
    estimates_s: dict[str, float]  # each route's flight time by the estimate (its kept PoIs too)
    uncovered: tuple[tuple[int, str], ...]  # (index, reason naming the nearest vehicle's shortfall)
    makespan_s: float
    single_vehicle_s: float | None  # one vehicle (the first) flying everything, for comparison
    solve_s: float
    objective: str = "makespan"
    distances_m: dict[str, float] | None = None  # each route's length

    def summary(self) -> dict[str, Any]:
        return {"objective": self.objective, "makespan_s": round(self.makespan_s, 1),
                "single_vehicle_s": None if self.single_vehicle_s is None else round(self.single_vehicle_s, 1),
                "solve_s": round(self.solve_s, 3),
                "routes": {name: [i + 1 for i in route] for name, route in self.routes.items()},
                "estimates_s": {name: round(s, 1) for name, s in self.estimates_s.items()},
                "distances_m": {name: round(m, 1) for name, m in (self.distances_m or {}).items()},
                "uncovered": [{"poi": i + 1, "reason": why} for i, why in self.uncovered]}


def allocate(starts: Sequence[VehicleStart], pois: Sequence[Poi], objective: str = "makespan",
             time_limit_s: float = 1.5, compare: bool = True) -> Allocation:
    """The PoIs split over the vehicles, each route in flight order within its own pack. ``compare``: also
    estimate one vehicle (the first) flying everything. Raises ValueError for no vehicle or an unknown
    objective, ImportError (saying what to install) without OR-Tools."""
    began, clock_began = time.monotonic(), monotonic()
    if not starts:
        raise ValueError("no vehicle to allocate the PoIs to")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    names = [s.name for s in starts]
    if len(set(names)) != len(names):
        raise ValueError(f"vehicle names must differ: {', '.join(names)}")
    import numpy as np

    from executive.mission.route.solver import distance_matrix
    kept = [(v, poi) for v, start in enumerate(starts) for poi in start.keep]
    points = ([(s.lat, s.lon) for s in starts] + [s.home for s in starts] + [(p.lat, p.lon) for p in pois]
              + [(p.lat, p.lon) for _, p in kept])
    metres = np.asarray(distance_matrix(points), dtype=float)
    n_v = len(starts)
    nodes = list(pois) + [p for _, p in kept]
    shared: dict[Any, Any] = {}
    arcs = [Arcs(start, v, n_v, nodes, metres, shared) for v, start in enumerate(starts)]
    barred = [[s.refuses(p, i + 1) for s in starts] for i, p in enumerate(pois)]
    reachable = [i for i in range(len(pois))
                 if any(barred[i][v] is None and arcs[v].alone(i) <= starts[v].budget_s for v in range(n_v))]
    uncovered = {i: _unreachable(i, pois[i], starts, arcs, barred[i])
                 for i in sorted(set(range(len(pois))) - set(reachable))}
    routes: dict[str, tuple[int, ...]] = {s.name: () for s in starts}
    flown: dict[str, list[Poi]] = {s.name: list(s.keep) for s in starts}
    if reachable or kept:
        solved = _solve(starts, metres, nodes, reachable, kept, len(pois), objective, began + time_limit_s, arcs,
                        barred)
        _insert_left_out(starts, nodes, solved, [i for i in reachable if all(i not in o for o in solved)], barred,
                         objective, arcs)
        for v, order in enumerate(solved):
            routes[starts[v].name] = tuple(i for i in order if i < len(pois))
            flown[starts[v].name] = [nodes[i] for i in order] if order else flown[starts[v].name]
        placed = {i for order in solved for i in order}
        for i in reachable:
            if i not in placed:
                uncovered[i] = (f"{pois[i].label(i + 1)}{_at(pois[i])}: no vehicle has the charge for it with the "
                                f"rest of its route")
        uncovered.update(_own_checks(starts, pois, routes, arcs, barred))
        for start in starts:
            if start.airborne and start.route is not None and routes[start.name]:
                flown[start.name] = [*start.keep, *(pois[i] for i in routes[start.name])]
    estimates, lengths = {}, {}
    for start in starts:
        own = flown[start.name]
        estimates[start.name] = start.flight_s(own) if own else 0.0
        lengths[start.name] = _length_m(start, own)
    single = None
    if compare and pois:
        single = _single_vehicle_s(starts[0], list(starts[0].keep) + list(pois))
    return Allocation(routes, estimates, tuple(sorted(uncovered.items())), max(estimates.values(), default=0.0),
                      single, monotonic() - clock_began, objective, lengths)


def _insert_left_out(starts: Sequence[VehicleStart], nodes: Sequence[Poi], solved: list[list[int]],
                     left_out: Sequence[int], barred: Sequence[Sequence[str | None]], objective: str,
                     arcs: Sequence[Arcs]) -> None:
    """Each PoI the search left out put where it fits best: in the route (``solved``: node indices, changed in
    place) and at the place whose estimate stays within that vehicle's pack, the shortest resulting flight (the
    least added, for ``distance``). A search cut short, by its time on a loaded machine or by its one solution on
    the stepped clock, can leave out PoIs a vehicle has the charge for (a fleet campaign's seed 1, mission 1: three
    PoIs called uncovered beside a survivor with 150 s to spare for each). Each place is costed on the arcs; the
    chosen one is held to the estimate itself."""
    n_pois = len(barred)
    for i in left_out:
        candidates: list[tuple[float, int, int]] = []
        for v, start in enumerate(starts):
            if barred[i][v] is not None:
                continue
            a, order = arcs[v], solved[v]
            total = (float(a.out[order[0]] + sum(a.between[x, y] for x, y in pairwise(order))
                           + a.back[order[-1]]) if order else 0.0)
            # Added after its own (a survey's, flown in their order): after the last of them.
            first = max((k + 1 for k, j in enumerate(order) if j >= n_pois), default=0) if start.keep_order else 0
            for k in range(first, len(order) + 1):
                before = order[k - 1] if k else None
                after = order[k] if k < len(order) else None
                enter = a.out[i] if before is None else a.between[before, i]
                leave = a.back[i] if after is None else a.between[i, after]
                was = (0.0 if before is None and after is None else a.out[after] if before is None
                       else a.back[before] if after is None else a.between[before, after])
                flight = total + float(enter + leave - was)
                if flight <= start.budget_s:
                    candidates.append((flight if objective == "makespan" else flight - total, v, k))
        for _, v, k in sorted(candidates):
            trial = solved[v][:k] + [i] + solved[v][k:]
            if starts[v].flight_s([nodes[j] for j in trial]) <= starts[v].budget_s:
                solved[v].insert(k, i)
                break


def _own_checks(starts: Sequence[VehicleStart], pois: Sequence[Poi], routes: dict[str, tuple[int, ...]],
                arcs: Sequence[Arcs], barred: Sequence[Sequence[str | None]]) -> dict[int, str]:
    """In flight, each route as its vehicle's own check will answer it (VehicleStart.refusal): a route it would
    refuse loses the PoI that costs it most until it would take it; each PoI taken off goes to the nearest other
    vehicle whose own check takes it beside its route, else it is uncovered with the refusal (returned, by index).
    ``routes`` is changed in place."""
    off: list[tuple[int, str]] = []
    for s in starts:
        route = list(routes[s.name])
        why = s.refusal([pois[i] for i in route])
        while route and why:
            k = min(range(len(route)),
                    key=lambda k: s.flight_s([*s.keep, *(pois[i] for i in route[:k] + route[k + 1:])]))
            off.append((route.pop(k), f"{s.name}'s own check of the change would refuse it ({why})"))
            why = s.refusal([pois[i] for i in route])
        routes[s.name] = tuple(route)
    refused: dict[int, str] = {}
    for i, why in off:
        others = sorted((v for v, s in enumerate(starts) if barred[i][v] is None and s.airborne),
                        key=lambda v: float(arcs[v].alone(i)))
        for v in others:
            s = starts[v]
            given = [*routes[s.name], i]
            if s.refusal([pois[j] for j in given]) is None:
                routes[s.name] = tuple(given)
                break
        else:
            refused[i] = f"{pois[i].label(i + 1)}{_at(pois[i])}: {why}, and no other vehicle's takes it"
    return refused


def _at(poi: Poi) -> str:
    return f" ({poi.where})" if poi.where else ""


class Arcs:
    """One vehicle's estimate decomposed over the model's arcs (seconds): ``start -> i`` the climb to i's
    altitude and the leg; ``i -> j`` i's hold and the leg (or the climb or descent it needs, if longer);
    ``i -> end`` i's hold, the leg home when closed, and the descent. Their sum over a route is
    estimate_flight_s of it. On a transit layer (``transit_layer``), a leg to a PoI not in a survey's run is the
    climb to the layer, the leg on it and the descent to the PoI (executive.mission.route.estimate.route_stops)."""

    def __init__(self, start: VehicleStart, v: int, n_v: int, nodes: Sequence[Poi], metres: Any,
                 shared: dict[Any, Any] | None = None):
        import numpy as np
        m = start.model
        stops = [start.stop(p) for p in nodes]
        alt = np.array([s.alt_m for s in stops], dtype=float)
        self.hold = np.array([s.hold_s for s in stops], dtype=float)
        first = 2 * n_v
        # Legs between PoIs at one altitude (theirs, or the layer of every PoI that says none) are flown alike
        # by every vehicle of the same speeds and holds: computed once for them (``shared``).
        layer = start.altitude_m
        up = down = np.zeros(len(stops))
        if start.transit_layer:  # from a PoI to the layer, and from the layer to a PoI (0: on it)
            on = np.abs(alt - layer) <= LAYER_TOLERANCE_M
            up = np.where(on, 0.0, np.where(alt < layer, (layer - alt) / m.climb_mps, (alt - layer) / m.descent_mps))
            down = np.where(on, 0.0, np.where(alt < layer, (layer - alt) / m.descent_mps,
                                              (alt - layer) / m.climb_mps))
        key = (m.cruise_mps, m.climb_mps, m.descent_mps, start.hold_s,
               start.altitude_m if any(p.alt is None for p in nodes) and any(p.alt is not None for p in nodes)
               else None, layer if start.transit_layer else None)
        if shared is not None and key in shared:
            self.between = shared[key]
        else:
            legs = metres[first:, first:] / m.cruise_mps
            if start.transit_layer:
                rise = alt[None, :] - alt[:, None]
                along = np.maximum(legs, np.where(rise > 0, rise / m.climb_mps, -rise / m.descent_mps))
                across = up[:, None] + legs + down[None, :]
                runs = np.array([p.in_run for p in nodes], dtype=bool)
                self.between = np.where(runs[None, :], along, across) + self.hold[:, None]
            elif key[-2] is None and (any(p.alt is None for p in nodes) or len({s.alt_m for s in stops}) <= 1):
                self.between = legs + self.hold[:, None]  # one altitude: no climb between PoIs
            else:
                rise = alt[None, :] - alt[:, None]
                change = np.where(rise > 0, rise / m.climb_mps, -rise / m.descent_mps)
                self.between = np.maximum(legs, change) + self.hold[:, None]
            if shared is not None:
                shared[key] = self.between
        self.out = alt / m.climb_mps + metres[v, first:] / m.cruise_mps
        if start.transit_layer:  # up to the layer, across, down to the PoI (but to one that goes on a run)
            runs = np.array([p.in_run for p in nodes], dtype=bool)
            self.out = np.where(runs, self.out, layer / m.climb_mps + metres[v, first:] / m.cruise_mps + down)
        back = metres[first:, n_v + v] / m.cruise_mps if start.closed else np.zeros(len(stops))
        if start.transit_layer and start.closed:  # its RTL climbs to the layer first
            self.back = self.hold + up + back + layer / m.descent_mps
        else:
            self.back = self.hold + back + alt / m.descent_mps

    def alone(self, i: int) -> float:
        return float(self.out[i] + self.back[i])


def _solve(starts: Sequence[VehicleStart], metres: Any, nodes: Sequence[Poi], free: Sequence[int],
           kept: Sequence[tuple[int, Poi]], n_pois: int, objective: str, deadline: float,
           arcs: Sequence[Arcs], barred: Sequence[Sequence[str | None]]) -> list[list[int]]:
    """Each vehicle's order over node indices (PoIs first, then the kept ones) by OR-Tools' routing library;
    ``barred[i][v]``: why vehicle v's limits keep it from PoI i (None: they do not)."""
    try:
        from ortools.constraint_solver import pywrapcp, routing_enums_pb2  # type: ignore[import-untyped]
    except ImportError:
        raise ImportError("allocating PoIs over a fleet needs OR-Tools: pip install 'bt-exec[fleet]' "
                          "(or .venv/bin/pip install ortools)") from None
    import numpy as np
    n_v = len(starts)
    first = 2 * n_v
    model_nodes = [*free, *(n_pois + k for k in range(len(kept)))]  # indices into `nodes`
    size = first + len(model_nodes)
    manager = pywrapcp.RoutingIndexManager(size, n_v, list(range(n_v)), list(range(n_v, 2 * n_v)))
    routing = pywrapcp.RoutingModel(manager)
    sel = np.array(model_nodes, dtype=int)
    # One matrix for the vehicles whose legs between PoIs are flown alike (their speeds, holds, altitudes): each
    # one's start row and end column are its own.
    groups: list[list[int]] = []
    for v in range(n_v):
        same = next((g for g in groups if arcs[g[0]].between is arcs[v].between), None)
        if same is None:
            groups.append([v])
        else:
            same.append(v)
    transits = [0] * n_v
    for group in groups:
        t = np.zeros((size, size))
        t[first:, first:] = arcs[group[0]].between[np.ix_(sel, sel)]
        for v in group:
            t[v, first:] = arcs[v].out[sel]
            t[first:, n_v + v] = arcs[v].back[sel]
        registered = routing.RegisterTransitMatrix(np.ceil(t * MS).astype(np.int64).tolist())
        for v in group:
            transits[v] = registered
    capacities = [math.floor(s.budget_s * MS) for s in starts]
    routing.AddDimensionWithVehicleTransitAndCapacity(transits, 0, capacities, True, "time")
    time_dim = routing.GetDimensionOrDie("time")
    if objective == "makespan":
        time_dim.SetGlobalSpanCostCoefficient(SPAN_WEIGHT)
        for v in range(n_v):
            routing.SetArcCostEvaluatorOfVehicle(transits[v], v)
        penalty = SPAN_WEIGHT * 10 * (max(capacities) + 1) * 2
    else:
        d = np.zeros((size, size))
        d[first:, first:] = metres[first:, first:][np.ix_(sel, sel)]
        for v, start in enumerate(starts):
            d[v, first:] = metres[v, first:][sel]
            if start.closed:
                d[first:, n_v + v] = metres[first:, n_v + v][sel]
        cost = routing.RegisterTransitMatrix(np.ceil(d).astype(np.int64).tolist())
        routing.SetArcCostEvaluatorOfAllVehicles(cost)
        penalty = int(10 * (np.max(d) + 1) * (len(model_nodes) + 1))
    for k, node in enumerate(model_nodes):
        index = manager.NodeToIndex(first + k)
        if node >= n_pois:  # kept: its own vehicle's, never dropped unless its pack cannot fly even those
            routing.VehicleVar(index).SetValues([-1, kept[node - n_pois][0]])  # -1: left out
            routing.AddDisjunction([index], penalty * 100)
        else:
            allowed = [v for v in range(n_v) if barred[node][v] is None and arcs[v].alone(node) <= starts[v].budget_s]
            if len(allowed) < n_v:  # (SetAllowedVehiclesForIndex takes no Python list in OR-Tools 9.15)
                routing.VehicleVar(index).SetValues([-1, *allowed])
            routing.AddDisjunction([index], penalty)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PARALLEL_CHEAPEST_INSERTION
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    solution = None
    first_routes: list[list[int]] = []
    if objective == "makespan" and free:
        first_routes = _first_routes(starts, metres, free, kept, n_pois, arcs, deadline, barred)
        _limit(params, deadline)
        routing.CloseModelWithParameters(params)
        index = {node: manager.NodeToIndex(first + k) for k, node in enumerate(model_nodes)}
        initial = routing.ReadAssignmentFromRoutes([[index[i] for i in r] for r in first_routes], True)
        if initial is not None:
            solution = routing.SolveFromAssignmentWithParameters(initial, params)
    if solution is None:
        _limit(params, deadline)
        solution = routing.SolveWithParameters(params)
    if solution is None:  # no time left for a search: the stretches (each within its pack), else nothing
        return first_routes or [[] for _ in starts]
    orders = []
    for v in range(n_v):
        index = routing.Start(v)
        order = []
        while not routing.IsEnd(index):
            node = manager.IndexToNode(index)
            if node >= first:
                order.append(model_nodes[node - first])
            index = solution.Value(routing.NextVar(index))
        orders.append(order)
    if sum(map(len, first_routes)) > sum(map(len, orders)):
        # A search cut short (a loaded machine: its first solution may drop every PoI, which the disjunctions
        # allow) never leaves out what the first routes, each within its pack, already fly.
        return first_routes
    return orders


def _limit(params: Any, deadline: float) -> None:
    """The search's time limit: what is left of the caller's, at least 0.1 s (to find a first solution)."""
    if stepped():  # a search a loaded machine cuts short by time would not repeat
        params.solution_limit = STEPPED_SOLUTIONS
        params.time_limit.FromSeconds(STEPPED_SAFETY_S)
        return
    params.time_limit.FromMilliseconds(max(100, int((deadline - time.monotonic()) * 1000)))


def _first_routes(starts: Sequence[VehicleStart], metres: Any, free: Sequence[int], kept: Sequence[tuple[int, Poi]],
                  n_pois: int, arcs: Sequence[Arcs], deadline: float,
                  barred: Sequence[Sequence[str | None]]) -> list[list[int]]:
    """The search's first routes (indices into the nodes: PoIs, then the kept ones): one tour through the free
    PoIs by PlanRoute's own local search, cut into one stretch of about equal flight per vehicle
    (executive.fleet.tour_split); each vehicle's kept PoIs first. A PoI its vehicle's limits bar is left out of
    its stretch (the search places it)."""
    import numpy as np

    from executive.fleet.tour_split import balanced, nearest_order, stretches
    from executive.mission.route.solver import improve
    n_v, first = len(starts), 2 * len(starts)
    rows = np.array([0, *(first + i for i in free)])
    d = metres[np.ix_(rows, rows)]
    # PlanRoute's own local search (2-opt, Or-opt), then its kicks (iterated local search) for a share of the
    # time: a shorter tour cuts into better stretches.
    tour = improve(d, nearest_order(d), True, kicks=0)
    until = time.monotonic() + TOUR_SHARE * (deadline - time.monotonic())
    seed = 0
    while (seed < STEPPED_TOUR_ROUNDS) if stepped() else time.monotonic() < until:
        seed += 1
        tour = improve(d, tour, True, seed=seed, kicks=TOUR_KICKS)
    kept_time = [0.0] * n_v
    for k, (v, _) in enumerate(kept):
        kept_time[v] += float(arcs[v].between[n_pois + k].mean())
    # Less a millisecond an arc: the model rounds each arc up to one (MS), and the stretches must fit it.
    budgets = [s.budget_s - kept_time[v] - (len(free) + len(kept) + 2) / MS for v, s in enumerate(starts)]
    cut = stretches([free[i] for i in tour], budgets, arcs)
    routes = [[n_pois + k for k, (owner, _) in enumerate(kept) if owner == v] for v in range(n_v)]
    for v, stretch in enumerate(cut):
        stretch = [i for i in stretch if barred[i][v] is None]
        if len(stretch) > 3:
            # A stretch of the tour flown as a route of its own: out from its start, back to its home.
            rows = np.array([v, *(first + i for i in stretch)])
            shorter = [stretch[i] for i in improve(metres[np.ix_(rows, rows)], list(range(len(stretch))), True,
                                                   kicks=0)]
            if _route_s(arcs[v], shorter) < _route_s(arcs[v], stretch):
                stretch = shorter
        routes[v] += stretch
    slack = (len(free) + len(kept) + 2) / MS
    routes = balanced(routes, [s.budget_s - slack for s in starts], arcs,
                      lambda i, w: i < n_pois and barred[i][w] is None,  # kept PoIs stay their vehicle's
                      math.inf if stepped()  # till no move helps: a loaded machine's cut would not repeat
                      else time.monotonic() + BALANCE_SHARE * max(0.0, deadline - time.monotonic()))
    return routes


def _route_s(a: Arcs, route: Sequence[int]) -> float:
    """A route's flight by the arcs (the estimate's sum over them)."""
    if not route:
        return 0.0
    inner = sum(float(a.between[x, y]) for x, y in pairwise(route))
    return float(a.out[route[0]]) + inner + float(a.back[route[-1]])


def _unreachable(i: int, poi: Poi, starts: Sequence[VehicleStart], arcs: Sequence[Arcs],
                 barred: Sequence[str | None]) -> str:
    """Why no vehicle can fly PoI ``i``: every vehicle's limits bar it (the nearest one's reason, as its own
    check says it), or the nearest one's shortfall among those they do not bar, as PlanRoute says a battery's."""
    free = [k for k in range(len(starts)) if barred[k] is None]
    if not free:
        k = min(range(len(starts)), key=lambda k: arcs[k].alone(i))
        return (f"{poi.label(i + 1)}{_at(poi)}: no vehicle's limits allow it; the nearest, {starts[k].name}: "
                f"{barred[k]}")
    v = min(free, key=lambda k: arcs[k].alone(i) - starts[k].budget_s)
    s = starts[v]
    seconds = arcs[v].alone(i)
    needed = s.model.battery_pct(seconds)
    return (f"{poi.label(i + 1)}{_at(poi)}: no vehicle can fly it within its pack; the nearest, {s.name}, would "
            f"need about {needed:.0f} % of its pack for it alone (about {seconds / 60:.1f} min), and has "
            f"{s.charge_pct:.0f} % less the {s.reserve_pct:.3g} % reserve, "
            f"{max(0.0, s.charge_pct - s.reserve_pct):.0f} %")


def _length_m(start: VehicleStart, pois: Sequence[Poi]) -> float:
    from executive.mission.geodesy import distance_m
    points = [(start.lat, start.lon), *((p.lat, p.lon) for p in pois)]
    if start.closed and pois:
        points.append(start.home)
    return sum(distance_m(a[0], a[1], b[0], b[1]) for a, b in pairwise(points))


def _single_vehicle_s(start: VehicleStart, pois: Sequence[Poi]) -> float:
    """One vehicle flying every PoI, its pack unlimited: its shortest route, by PlanRoute's own planner."""
    from executive.mission.route.solver import plan_route
    route = plan_route((start.lat, start.lon), [(p.lat, p.lon) for p in pois], "best", start.closed)
    return start.flight_s([pois[i] for i in route.order])
