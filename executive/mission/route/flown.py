"""The points a flight over its PoIs flies through, legs on a transit layer included: the one walk the mission
builder (executive.mission.builder) and the estimate (executive.mission.route.estimate) both take. Light: no
solver, so that ``bt-exec check`` builds a mission without loading one."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

# A PoI this close to the layer is on it: no climb to it, nor descent from it.
LAYER_TOLERANCE_M = 0.5


@dataclass(frozen=True)
class Flown:
    """A point a flight flies through: a PoI's waypoint (``poi``: its index), or a leg's own (a detour around a
    fence zone, or with ``transit`` a climb to or descent from the transit layer)."""

    lat: float
    lon: float
    alt_m: float
    poi: int | None = None
    transit: bool = False


def flown_points(pois: Sequence[Any], altitude_m: float, transit_layer: bool = False,
                 detours: Sequence[Sequence[tuple[float, float]]] = (), closed: bool = False) -> list[Flown]:
    """The points of a flight over ``pois`` (executive.mission.types.Poi) in this order, after its take-off to
    ``altitude_m``: each leg's detours, then the PoI at its own altitude (else ``altitude_m``); ``closed``, the
    way home's detours. With ``transit_layer``, each leg that does not go on along a survey's run (``in_run``) on
    the layer: a point over the PoI it leaves and one over the PoI it leads to, each at ``altitude_m``, where that
    PoI is off the layer (and ``closed``, the climb over the last). The one walk the mission builder and the
    estimate both take (executive.mission.builder, :func:`route_stops`)."""
    def off(alt: float) -> bool:
        return abs(alt - altitude_m) > LAYER_TOLERANCE_M
    out: list[Flown] = []
    alt = altitude_m
    for leg, poi in enumerate(pois):
        before, alt = alt, poi.alt if poi.alt is not None else altitude_m
        transit = transit_layer and not poi.in_run
        if transit and leg and off(before):
            out.append(Flown(pois[leg - 1].lat, pois[leg - 1].lon, altitude_m, transit=True))
        out += [Flown(lat, lon, altitude_m if transit else alt) for lat, lon in (detours[leg] if leg < len(detours)
                                                                                 else ())]
        if transit and off(alt):
            out.append(Flown(poi.lat, poi.lon, altitude_m, transit=True))
        out.append(Flown(poi.lat, poi.lon, alt, poi=leg))
    if closed and pois:
        if transit_layer and off(alt):
            out.append(Flown(pois[-1].lat, pois[-1].lon, altitude_m, transit=True))
        out += [Flown(lat, lon, out[-1].alt_m) for lat, lon in (detours[len(pois)] if len(pois) < len(detours)
                                                               else ())]
    return out


def in_flight_order(pois: Sequence[Any], order: Sequence[int], on_run: bool = False) -> list[Any]:
    """``pois`` in the planned ``order``, each one's ``in_run`` kept only where the leg to it goes on along its run
    (from the PoI before it as read, or, the run flown backwards, from the one after it): the planner may start a
    band's grid anywhere and join its points otherwise. Kept blindly, the first leg from the take-off ran at the
    work's altitude across another vehicle's band (fleet campaign seed 7, mission 391: alpha, 0.4 m from charlie).
    ``on_run``: the flight is on the run the first PoI as read goes on (a change in flight, mid-run)."""
    out = []
    for k, i in enumerate(order):
        poi, before = pois[i], order[k - 1] if k else (-1 if on_run else None)
        along = before is not None and ((before == i - 1 and getattr(poi, "in_run", False))
                                        or (before == i + 1 and getattr(pois[before], "in_run", False)))
        out.append(dataclasses.replace(poi, in_run=along) if getattr(poi, "in_run", False) != along else poi)
    return out
