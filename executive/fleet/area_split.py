"""A survey area split over the fleet: one band of whole transects per vehicle, of about equal flight time.

The cuts run along the transects (the bands follow one another across them), midway between two transects of
the whole area's grid, so that no transect is shared and each vehicle flies a lawn-mower of its own. Where the
cuts fall is chosen on the whole grid: each vehicle, in order across the area (by where its home is), takes the
consecutive transects that keep the longest flight, by PlanRoute's estimate from its home, as short as a
bisection finds it, within its pack. Each band is then gridded as a survey is (executive.mission.survey) and
flown in the grid's order; a vehicle's mission file carries its band as the survey's area.

A band's own transects are laid on the whole area's (its survey's ``offset_m``: through a transect of the whole
grid), so the two either side of a cut are one spacing apart, as in the whole grid. Laid from the band's own
extent, as QGC lays a survey, they were 0 to 2 spacings apart, and two vehicles at the survey's altitude flew
transects of neighbouring bands 11.6 m apart where the spacing was 44 m (fleet campaign seed 7, mission 53).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from typing import Any

from executive.fleet.allocation import Allocation, VehicleStart
from executive.mission.survey import Survey
from executive.mission.survey.area import Area
from executive.mission.survey.grid import from_plane, line_offset_m, to_plane
from executive.mission.types import Poi
from executive.schema.clock import monotonic

Plane = tuple[float, float]


def across(angle_deg: float) -> Plane:
    """The unit vector (east, north) across the transects, which run along ``angle_deg`` from north."""
    a = math.radians(angle_deg)
    return math.cos(a), -math.sin(a)


def clip(ring: Sequence[Plane], normal: Plane, low: float, high: float) -> list[Plane]:
    """The part of ``ring`` between ``low`` and ``high`` along ``normal`` (Sutherland-Hodgman, twice)."""
    def half(points: Sequence[Plane], keep: Any) -> list[Plane]:
        out: list[Plane] = []
        for k, b in enumerate(points):
            a = points[k - 1]
            da, db = keep(a), keep(b)
            if db >= 0:
                if da < 0:
                    out.append(_between(a, b, da, db))
                out.append(b)
            elif da >= 0:
                out.append(_between(a, b, da, db))
        return out

    def at(p: Plane) -> float:
        return p[0] * normal[0] + p[1] * normal[1]

    inside = half(ring, lambda p: at(p) - low)
    return half(inside, lambda p: high - at(p)) if inside else []


def _between(a: Plane, b: Plane, da: float, db: float) -> Plane:
    t = da / (da - db)
    return a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])


def shoelace_m2(ring: Sequence[Plane]) -> float:
    return abs(sum(a[0] * b[1] - b[0] * a[1] for a, b in zip(ring, [*ring[1:], ring[0]]))) / 2


def bands(survey: Survey, starts: Sequence[VehicleStart]) -> tuple[list[list[tuple[float, float]]], list[int]]:
    """Each vehicle's part of the area ((lat, lon) vertices; [] for none) and the order the vehicles take the
    bands in across the area (indices into ``starts``)."""
    polygon = list(survey.area.polygon)
    lat0, lon0 = polygon[0]
    ring = [to_plane(lat, lon, lat0, lon0) for lat, lon in polygon]
    normal = across(survey.angle_deg)

    def at(p: Plane) -> float:
        return p[0] * normal[0] + p[1] * normal[1]

    whole = survey.pois()
    through = (whole[0].lat, whole[0].lon)
    transects: dict[str, list[Poi]] = {}
    for poi in whole:
        transects.setdefault((poi.name or "").split()[1] if poi.name else "0", []).append(poi)
    lines = sorted(transects.values(), key=lambda t: at(to_plane(t[0].lat, t[0].lon, lat0, lon0)))
    positions = [at(to_plane(t[0].lat, t[0].lon, lat0, lon0)) for t in lines]
    cuts = [(a + b) / 2 for a, b in itertools.pairwise(positions)]  # between transect k and k+1
    order = sorted(range(len(starts)), key=lambda v: at(to_plane(starts[v].lat, starts[v].lon, lat0, lon0)))
    budgets = [starts[v].budget_s for v in order]

    low_edge, high_edge = min(at(p) for p in ring) - 1.0, max(at(p) for p in ring) + 1.0

    def band(first: int, last: int) -> list[tuple[float, float]]:
        low = cuts[first - 1] if first > 0 else low_edge
        high = cuts[last] if last < len(cuts) else high_edge
        return [from_plane(e, n, lat0, lon0) for e, n in clip(ring, normal, low, high)]

    def flight(v: int, first: int, last: int) -> float:
        """The band's own grid, laid as the vehicle's mission will lay it, by PlanRoute's estimate."""
        try:
            grid = part_survey(survey, band(first, last), v + 1, through).pois()
        except ValueError:
            return math.inf
        return starts[order[v]].flight_s(grid)

    ranges = _ranges(len(lines), budgets, flight)
    parts: list[list[tuple[float, float]]] = [[] for _ in starts]
    for v, span in enumerate(ranges):
        if span is not None:
            parts[order[v]] = band(*span)
    return parts, order


def _ranges(n: int, budgets: Sequence[float], flight: Any) -> list[tuple[int, int] | None]:
    """Consecutive transect ranges, one per vehicle in order, the longest flight as short as the bisection
    finds it (each within its budget); the last vehicle's range ends at the last transect where they fit."""
    memo: dict[tuple[int, int, int], float] = {}

    def cost(v: int, first: int, last: int) -> float:
        key = (v, first, last)
        if key not in memo:
            memo[key] = flight(v, first, last)
        return memo[key]

    def greedy(limit: float) -> tuple[list[tuple[int, int] | None], int]:
        out: list[tuple[int, int] | None] = []
        at = 0
        for v in range(len(budgets)):
            cap = min(limit, budgets[v])
            lo, hi = at, n - 1  # the farthest last transect that fits, by bisection (a longer band flies longer)
            if at >= n or cost(v, at, at) > cap:
                out.append(None)
                continue
            while lo < hi:
                mid = (lo + hi + 1) // 2
                if cost(v, at, mid) <= cap:
                    lo = mid
                else:
                    hi = mid - 1
            out.append((at, lo))
            at = lo + 1
        return out, at

    high = max(cost(v, 0, n - 1) for v in range(len(budgets)))
    best, covered = greedy(high)
    low = 0.0
    for _ in range(30):
        if high - low < 1.0:
            break
        middle = (low + high) / 2
        got, done = greedy(middle)
        if done >= covered and done == n:
            best, covered, high = got, done, middle
        else:
            low = middle
    return best


def part_survey(survey: Survey, part: Sequence[tuple[float, float]], number: int,
                through: tuple[float, float] | None = None) -> Survey:
    """The survey over one band, its transects on the whole area's (through ``through``, a point on one of
    them: :func:`whole_line_point`)."""
    through = through or whole_line_point(survey)
    return dataclasses.replace(survey, area=Area(tuple(part), f"{survey.area.where} (part {number})"),
                               offset_m=line_offset_m(part, survey.angle_deg, through))


def whole_line_point(survey: Survey) -> tuple[float, float]:
    """A point on a transect of the whole area's grid (its first point)."""
    first = survey.pois()[0]
    return first.lat, first.lon


def split_survey(survey: Survey, starts: Sequence[VehicleStart], notes: list[str]) -> tuple[
        list[Poi], Allocation, dict[str, list[Poi]], dict[str, list[tuple[float, float]]]]:
    """The survey split in one band per vehicle: (every band's grid, band after band; the allocation, its routes
    indices into those; each vehicle's grid; each vehicle's band)."""
    began = monotonic()
    parts, order = bands(survey, starts)
    through = whole_line_point(survey)
    pois: list[Poi] = []
    routes: dict[str, tuple[int, ...]] = {}
    estimates: dict[str, float] = {}
    shares: dict[str, list[Poi]] = {}
    areas: dict[str, list[tuple[float, float]]] = {}
    uncovered: list[tuple[int, str]] = []
    for v, start in enumerate(starts):
        grid = part_survey(survey, parts[v], order.index(v) + 1, through).pois() if parts[v] else []
        routes[start.name] = tuple(range(len(pois), len(pois) + len(grid)))
        pois += grid
        shares[start.name] = grid
        estimates[start.name] = start.flight_s(grid) if grid else 0.0
        if parts[v]:
            areas[start.name] = parts[v]
        outside = [(i, why) for i, p in zip(routes[start.name], grid) for why in [start.refuses(p, i + 1)] if why]
        if outside:
            uncovered += [(i, f"{start.name}'s part of the survey: {why}") for i, why in outside]
        elif grid and estimates[start.name] > start.budget_s:
            needed = start.model.battery_pct(estimates[start.name])
            uncovered += [(i, f"{start.name}'s part of the survey needs about {needed:.0f} % of its pack; "
                              f"{start.charge_pct:.0f} % less the {start.reserve_pct:g} % reserve is "
                              f"{start.charge_pct - start.reserve_pct:.0f} %") for i in routes[start.name]]
    whole = survey.pois()
    if not any(parts):
        raise ValueError(f"no vehicle can fly even one transect of {survey.area.where} within its pack")
    covered = sum(shoelace_m2(_plane(p)) for p in parts if p)
    full = shoelace_m2(_plane(list(survey.area.polygon)))
    if covered < full * 0.999:
        notes.append(f"the packs do not take the whole survey: {100 * (1 - covered / full):.0f} % of "
                     f"{survey.area.where} is in no vehicle's part")
        uncovered.append((len(pois), f"{survey.area.where}: {100 * (1 - covered / full):.0f} % of the area is in "
                                     f"no vehicle's part: no pack takes its transects"))
    single = starts[0].flight_s(whole)
    allocation = Allocation(routes, estimates, tuple(uncovered), max(estimates.values(), default=0.0), single,
                            monotonic() - began, "makespan", {s.name: _metres(s, shares[s.name])
                                                                   for s in starts})
    return pois, allocation, shares, areas


def _plane(polygon: Sequence[tuple[float, float]]) -> list[Plane]:
    lat0, lon0 = polygon[0]
    return [to_plane(lat, lon, lat0, lon0) for lat, lon in polygon]


def _metres(start: VehicleStart, pois: Sequence[Poi]) -> float:
    from executive.mission.geodesy import distance_m
    points = [(start.lat, start.lon), *((p.lat, p.lon) for p in pois), *([start.home] if pois else [])]
    return sum(distance_m(a[0], a[1], b[0], b[1]) for a, b in itertools.pairwise(points))


def survey_pois(survey: Survey, part: Sequence[tuple[float, float]]) -> dict[str, Any]:
    """A vehicle's mission file's ``pois:``: the fleet's survey, as its keys resolved it, over the vehicle's part."""
    keys: dict[str, Any] = {"area": [[lat, lon] for lat, lon in part], "altitude_m": survey.altitude_m,
                            "spacing_m": survey.spacing_m, "angle_deg": survey.angle_deg,
                            "turnaround_m": survey.turnaround_m, "entry": str(survey.entry),
                            "photos": survey.photos, "trigger_in_turnaround": survey.trigger_in_turnaround,
                            "offset_m": line_offset_m(part, survey.angle_deg, whole_line_point(survey))}
    if survey.trigger_m is not None:
        keys["trigger_distance_m"] = survey.trigger_m
    return {"survey": keys}
