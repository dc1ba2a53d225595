"""The flight a route needs (climb, legs, holds, return, descent) and what it is held to before the upload."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

from executive.mission.route.flown import flown_points, in_flight_order
from executive.mission.route.solver import (
    RoutePlan,
    plan_route,
)


@dataclass(frozen=True)
class FlightModel:
    """How fast the vehicle flies and how long its pack lasts, for the estimate before take-off."""

    cruise_mps: float = 5.0
    climb_mps: float = 2.5
    descent_mps: float = 1.5
    endurance_s: float = 900.0  # flight time on a full pack

    def battery_pct(self, seconds: float) -> float:
        return 100.0 * seconds / self.endurance_s


@dataclass(frozen=True)
class Stop:
    """A point the route visits: where, at what height above home, and how long it holds there."""

    lat: float
    lon: float
    alt_m: float
    hold_s: float = 0.0


def estimate_flight_s(start: tuple[float, float], stops: Sequence[Stop], closed: bool, model: FlightModel) -> float:
    """Take-off climb, each leg at cruise speed (or the climb/descent it needs, if longer), the holds, the
    return leg when ``closed``, and the descent to the ground."""
    if not stops:
        return 0.0
    from pyproj import Geod
    geod = Geod(ellps="WGS84")
    lats = [start[0]] + [s.lat for s in stops] + ([start[0]] if closed else [])
    lons = [start[1]] + [s.lon for s in stops] + ([start[1]] if closed else [])
    _, _, legs = geod.inv(lons[:-1], lats[:-1], lons[1:], lats[1:])
    alts = [stops[0].alt_m] + [s.alt_m for s in stops] + ([stops[-1].alt_m] if closed else [])
    seconds = stops[0].alt_m / model.climb_mps
    for leg_m, a, b in zip(legs, alts, alts[1:]):
        climb = (b - a) / model.climb_mps if b > a else (a - b) / model.descent_mps
        seconds += max(float(leg_m) / model.cruise_mps, climb)
    seconds += sum(s.hold_s for s in stops)
    return seconds + alts[-1] / model.descent_mps


def route_stops(pois: Sequence[Any], altitude_m: float, hold_s: float, transit_layer: bool = False,
                detours: Sequence[Sequence[tuple[float, float]]] = (), closed: bool = False) -> list[Stop]:
    """:func:`flown_points` as the estimate's stops: a PoI's with its hold (else ``hold_s``)."""
    return [Stop(f.lat, f.lon, f.alt_m, 0.0 if f.poi is None else
                 pois[f.poi].hold_s if pois[f.poi].hold_s is not None else hold_s)
            for f in flown_points(pois, altitude_m, transit_layer, detours, closed)]


@dataclass(frozen=True)
class RouteParameters:
    """What PlanRoute (and ``bt-exec plan``) plan with: its ports, in one place."""

    altitude_m: float
    method: str = "best"
    end: str = "rtl"
    hold_s: float = 0.0
    cruise_speed_mps: float = FlightModel.cruise_mps
    climb_speed_mps: float = FlightModel.climb_mps
    descent_speed_mps: float = FlightModel.descent_mps
    endurance_min: float = FlightModel.endurance_s / 60
    battery_reserve_pct: float = 20.0
    max_distance_m: float = 0.0  # 0: no limit
    fence_margin_m: float = 5.0  # how far a leg keeps from a fence zone's edge
    transit_layer: bool = False  # every leg at altitude_m, down to a PoI only over it (BuildMission's)

    @classmethod
    def from_ports(cls, params: dict[str, Any]) -> RouteParameters:
        """From the parameters bound to a leaf's ports (PlanRoute's, or any leaf's with its role)."""
        return cls(**{f.name: params[f.name] for f in dataclasses.fields(cls) if f.name in params})

    @property
    def model(self) -> FlightModel:
        return FlightModel(self.cruise_speed_mps, self.climb_speed_mps, self.descent_speed_mps,
                           self.endurance_min * 60.0)


def plan_pois(pois: Sequence[Any], start: tuple[float, float], p: RouteParameters,
              keep_order: bool = False, zones: Sequence[Any] = (), home: tuple[float, float] | None = None,
              landings: Sequence[tuple[float, float]] = (), on_run: bool = False) -> tuple[list[Any], RoutePlan]:
    """``pois`` (executive.mission.types.Poi) in flight order, and the route with its estimated flight; each one's
    ``in_run`` as that order has it (``on_run``: from ``start`` on the first PoI's run: executive.mission.route.flown
    .in_flight_order).

    With fence ``zones`` (executive.mission.fence.FenceShape), legs go around them by ``fence_margin_m``
    (executive.mission.route.detours), the order is planned over those lengths, and ValueError says which
    point no clear leg reaches. ``landings`` (rally points the autopilot's RTL may end at, beside the take-off
    point) give the route's ``farthest_return_m``: the longest way from any point of it to its nearest landing
    place, what an emergency return can need."""
    method = "as-given" if keep_order else p.method
    closed = p.end == "rtl"
    points = [(poi.lat, poi.lon) for poi in pois]
    legs = _legs_around(zones, start, points, pois, p.fence_margin_m, home) if zones else None
    route = plan_route(start, points, method, closed, matrix=legs.matrix if legs is not None else None)
    ordered = in_flight_order(pois, route.order, on_run)
    nodes = [0] + [i + 1 for i in route.order] + ([0] if closed else [])
    detours = tuple(tuple(legs.corners(a, b)) for a, b in pairwise(nodes)) if legs is not None else ()
    stops = route_stops(ordered, p.altitude_m, p.hold_s, p.transit_layer, detours, closed)
    seconds = estimate_flight_s(start, stops, closed, p.model)
    return ordered, RoutePlan(route.order, route.length_m, closed, method, seconds, p.model.battery_pct(seconds),
                              detours if any(detours) else (), farthest_return(stops, [start, *landings]), p)


def farthest_return(stops: Sequence[Stop], landings: Sequence[tuple[float, float]]) -> float:
    """The longest of the straight ways from each stop to its nearest landing place (m)."""
    from executive.mission.geodesy import distance_m
    return max((min(distance_m(s.lat, s.lon, lat, lon) for lat, lon in landings) for s in stops), default=0.0)


def _legs_around(zones: Sequence[Any], start: tuple[float, float], points: list[tuple[float, float]],
                 pois: Sequence[Any], margin_m: float, home: tuple[float, float] | None) -> Any:
    from executive.mission.route.detours import Zones
    from executive.mission.route.solver import DENSE_MAX
    if len(points) > DENSE_MAX:
        raise ValueError(f"{len(points)} PoIs among fence zones: legs around zones are planned over at most "
                         f"{DENSE_MAX} PoIs")
    area = Zones(zones, start, margin_m, home)
    labels = ["the take-off point"] + [poi.label(n) + (f" ({poi.where})" if poi.where else "")
                                       for n, poi in enumerate(pois, start=1)]
    problem = area.unreachable([start, *points], labels)
    if problem:
        raise ValueError(problem)
    legs = area.legs([start, *points])
    import numpy as np
    blocked = np.argwhere(~np.isfinite(legs.matrix))
    if len(blocked):
        a, b = (int(v) for v in blocked[0])
        raise ValueError(f"no leg from {labels[a]} to {labels[b]} stays inside the fence and "
                         f"{margin_m:g} m clear of its zones")
    return legs


def far_pois_hint(pois: Sequence[Any], start: tuple[float, float]) -> str:
    """The swapped-coordinates hint for the first PoI that has one (for a route no battery flies), or ""."""
    from executive.mission.geodesy import swapped_hint
    for number, poi in enumerate(pois, start=1):
        hint = swapped_hint(poi.lat, poi.lon, *start)
        if hint:
            return f"; {poi.label(number)} ({poi.where})" + hint.removeprefix(";")
    return ""


def battery_shortfall(route: RoutePlan, charge_pct: float, reserve_pct: float) -> str | None:
    """Why ``charge_pct`` less ``reserve_pct`` cannot fly ``route``, or None."""
    needed = route.battery_needed_pct or 0.0
    if needed <= charge_pct - reserve_pct:
        return None
    return (f"not enough battery: the route needs about {needed:.0f} % of the pack ({route.length_m:.0f} m, "
            f"about {route.flight_time_s / 60:.1f} min); {charge_pct:.0f} % left less the {reserve_pct:g} % "
            f"reserve is {charge_pct - reserve_pct:.0f} %")
