"""A fleet planned before take-off: each vehicle's home, the work split over the vehicles, and each vehicle's share
planned again as its own mission file plans it (the loader's checks and PlanRoute's, from its home)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from executive.fleet.allocation import Allocation, VehicleStart, allocate
from executive.fleet.file import Fleet, FleetVehicle
from executive.mission.types import Poi

HOME_SPACING_M = 3.0  # vehicles given no home of their own take off this far apart, east of the fleet's home


@dataclass
class FleetPlan:
    fleet: Fleet
    homes: dict[str, tuple[float, float, float]]
    pois: list[Poi]  # the work, as read (or the survey parts' grids, part after part)
    allocation: Allocation
    shares: dict[str, list[Poi]]  # each vehicle's PoIs in flight order
    notes: list[str] = field(default_factory=list)
    areas: dict[str, list[tuple[float, float]]] = field(default_factory=dict)  # a survey: each vehicle's part

    @property
    def uncovered(self) -> list[str]:
        return [why for _, why in self.allocation.uncovered]

    def document(self, vehicle: FleetVehicle) -> dict[str, Any]:
        """The vehicle's own mission file, its share in it (a survey: its part of the area, gridded there)."""
        document = self.fleet.mission_document(vehicle, self.shares[vehicle.name])
        if vehicle.name in self.areas and self.fleet.work.survey is not None:
            from executive.fleet.area_split import survey_pois
            document["pois"] = survey_pois(self.fleet.work.survey, self.areas[vehicle.name])
        return document

    def summary(self) -> dict[str, Any]:
        a = self.allocation
        return {"fleet": str(self.fleet.path), "name": self.fleet.name, "objective": a.objective,
                "makespan_s": round(a.makespan_s, 1),
                "single_vehicle_s": None if a.single_vehicle_s is None else round(a.single_vehicle_s, 1),
                "solve_s": round(a.solve_s, 3), "notes": self.notes,
                "vehicles": [{"name": v.name, "home": list(self.homes[v.name]),
                              "altitude_m": v.parameters.get("altitude_m"),
                              "pois": [i + 1 for i in a.routes[v.name]],
                              "estimate_s": round(a.estimates_s[v.name], 1),
                              "battery_needed_pct": round(100 * a.estimates_s[v.name] /
                                                          v.route_parameters().model.endurance_s, 1),
                              "length_m": round((a.distances_m or {}).get(v.name, 0.0), 1),
                              "area": [list(p) for p in self.areas.get(v.name, [])] or None}
                             for v in self.fleet.vehicles],
                "uncovered": [{"poi": i + 1, "reason": why} for i, why in a.uncovered]}


Home = tuple[float, float, float]


def homes_of(fleet: Fleet, home: Home | None = None) -> tuple[dict[str, Home], list[str]]:
    """Each vehicle's home: its own, else ``home`` (``--home``), else the work's home or its first PoI, a few
    metres apart; and what was assumed."""
    notes: list[str] = []
    homes: dict[str, tuple[float, float, float]] = {}
    base = home
    missing = [v for v in fleet.vehicles if v.home is None]
    if missing and base is None:
        document = fleet.work.load()
        if document.home_position is not None:
            base = (*document.home_position, document.home.alt if document.home else 0.0)
        elif document.pois:
            base = (document.pois[0].lat, document.pois[0].lon, 0.0)
            notes.append(f"no home for {', '.join(v.name for v in missing)}: planned from PoI 1 (give each "
                         f"vehicle a home: [lat, lon], or --home LAT,LON)")
    from pyproj import Geod
    geod = Geod(ellps="WGS84")
    for k, vehicle in enumerate(missing):
        assert base is not None
        lon, lat, _ = geod.fwd(base[1], base[0], 90.0, k * HOME_SPACING_M) if k else (base[1], base[0], 0.0)
        homes[vehicle.name] = (lat, lon, base[2])
    for vehicle in fleet.vehicles:
        if vehicle.home is not None:
            homes[vehicle.name] = vehicle.home
    return homes, notes


def landing_note(fleet: Fleet, homes: dict[str, Home]) -> str | None:
    """Homes closer than ``horizontal_m``: what the coordinator does about them (executive.fleet.landings)."""
    from executive.mission.geodesy import distance_m
    names = [v.name for v in fleet.vehicles]
    close = [f"{a} and {b} {d:.0f} m" for i, a in enumerate(names) for b in names[i + 1:]
             for d in [distance_m(homes[a][0], homes[a][1], homes[b][0], homes[b][1])] if d < fleet.horizontal_m]
    if not close:
        return None
    return (f"homes closer than horizontal_m ({fleet.horizontal_m:g} m): {', '.join(close)} apart; those take "
            f"off in turn (the higher layer first, the other waiting on the ground) and land in turn (the lower "
            f"layer first, the other holding on its layer)")


def work_level_note(fleet: Fleet, work: Sequence[Poi]) -> str | None:
    """The layers lifted over the work's own level (executive.fleet.file.Layers), or a vehicle whose own
    ``altitude_m`` is on it: that one flies to its work, and to work handed over, on the others' work level, where
    only the separation watch keeps them apart."""
    from executive.fleet.positions import level_m
    altitudes = sorted({p.alt for p in work if p.alt is not None})
    notes = []
    mission_altitude = fleet.mission.parameters.get("altitude_m")
    layers = fleet.layers
    if layers is not None and isinstance(mission_altitude, (int, float)) \
            and layers.base(float(mission_altitude)) != mission_altitude:
        levels = ", ".join(f"{a:g}" for a in layers.levels)
        notes.append(f"the layers are lifted over the work's own level ({levels} m): vehicle k transits at "
                     f"{layers.base(float(mission_altitude)):g} + k x {fleet.layer_m:g} m, not at the mission's "
                     f"altitude_m {mission_altitude:g} + k x {fleet.layer_m:g} m")
    on = [(v.name, float(layer)) for v in fleet.vehicles for layer in [v.parameters.get("altitude_m")]
          if isinstance(layer, (int, float)) and any(abs(layer - a) < level_m(fleet.layer_m) for a in altitudes)]
    if on:
        names = ", ".join(f"{name}'s layer, its own altitude_m ({layer:g} m)," for name, layer in on)
        levels = ", ".join(f"{a:g}" for a in altitudes)
        notes.append(f"{names} is the work's own level ({levels} m): to and from its work, and to work handed "
                     f"over, it crosses the others' work on their level, kept apart there only by the separation "
                     f"watch")
    return "; ".join(notes) or None


def plan_fleet(fleet: Fleet, home: tuple[float, float, float] | None = None,
               time_limit_s: float | None = None) -> FleetPlan:
    """The fleet's work over its vehicles from their homes, on full packs (ImportError without OR-Tools)."""
    homes, notes = homes_of(fleet, home)
    note = landing_note(fleet, homes)
    if note:
        notes.append(note)
    starts = [VehicleStart.planned(v.name, homes[v.name][:2], homes[v.name][:2], v.route_parameters(),
                                   limits=v.limits())
              for v in fleet.vehicles]
    limit = fleet.time_limit_s if time_limit_s is None else time_limit_s
    if fleet.work.survey is not None:
        from executive.fleet.area_split import split_survey
        grids, allocation, shares, areas = split_survey(fleet.work.survey, starts, notes)
        note = work_level_note(fleet, grids)
        return FleetPlan(fleet, homes, grids, allocation, shares, [*notes, note] if note else notes, areas)
    pois = fleet.work.read()
    note = work_level_note(fleet, pois)
    if note:
        notes.append(note)
    allocation = allocate(starts, pois, fleet.objective, limit)
    shares = {name: [pois[i] for i in route] for name, route in allocation.routes.items()}
    return FleetPlan(fleet, homes, pois, allocation, shares, notes)
