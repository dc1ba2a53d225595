"""INTERIM (removed when h-fleetplan is merged): the fleet file and the allocation as FLEET.md fixes them, as small
as the coordinator's tests need. Fleetplan's ``file.py`` and ``allocation.py`` replace it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import yaml

from executive.autopilots.identity import Autopilot
from executive.cli.inputs import leaves
from executive.mission.files import FileFormat
from executive.mission.pois import PoiSource
from executive.mission.route.estimate import FlightModel, Stop, estimate_flight_s
from executive.mission.types import Poi
from executive.schema.yaml_source import Problems, SchemaError
from executive.tree.loader.mission_file import Mission, load_mission


@dataclass(frozen=True)
class VehicleApi:
    url: str
    token_file: Path | None = None
    ca: Path | None = None
    fingerprint: str | None = None


@dataclass(frozen=True)
class FleetVehicle:
    name: str
    connection: str | None
    api: VehicleApi | None
    autopilot: Autopilot
    sysid: int | None
    home: tuple[float, float, float] | None
    parameters: dict[str, Any]
    tree: Path | None
    where: str
    index: int


@dataclass(frozen=True)
class Fleet:
    path: Path
    name: str
    mission: Mission
    vehicles: tuple[FleetVehicle, ...]
    work: PoiSource
    objective: str = "makespan"
    time_limit_s: float = 2.0
    layer_m: float = 5.0
    horizontal_m: float = 15.0
    lost_after_s: float = 10.0

    def mission_document(self, vehicle: FleetVehicle, pois: Sequence[Poi]) -> dict[str, Any]:
        doc: dict[str, Any] = yaml.safe_load(self.mission.path.read_text())
        doc["tree"] = str(vehicle.tree or self.mission.tree.path)
        doc["pois"] = [{k: v for k, v in dict(lat=p.lat, lon=p.lon, alt=p.alt, hold_s=p.hold_s, photo=p.photo,
                                              name=p.name).items() if v is not None} for p in pois]
        doc["parameters"] = dict(vehicle.parameters)
        doc["name"] = f"{self.name}: {vehicle.name}"
        if vehicle.autopilot is not Autopilot.ANY:
            doc["autopilot"] = vehicle.autopilot.value
        return doc


def load_fleet(path: str | Path) -> Fleet:
    path = Path(path)
    try:
        v = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise Problems([SchemaError(str(path), str(exc))]) from None
    if not isinstance(v, dict) or "mission" not in v or not v.get("vehicles"):
        raise Problems([SchemaError(f"{path}:1", "a fleet file needs mission: and vehicles:")])
    mission = load_mission(path.parent / v["mission"], leaves())
    sep = v.get("separation") or {}
    layer = float(sep.get("layer_m", 5.0))
    names: set[str] = set()
    vehicles = []
    for k, item in enumerate(v["vehicles"]):
        name = str(item["name"])
        if name in names:
            raise Problems([SchemaError(f"{path}:1", f"vehicle {name!r} is named twice")])
        names.add(name)
        params = dict(mission.parameters)
        params["altitude_m"] = float(params.get("altitude_m", 30.0)) + k * layer
        params.update(item.get("parameters") or {})
        api = item.get("api")
        home = item.get("home")
        vehicles.append(FleetVehicle(
            name, item.get("connection"),
            VehicleApi(str(api), Path(path.parent / item["token_file"]) if item.get("token_file") else None)
            if api else None,
            Autopilot(item.get("autopilot", "any")), item.get("sysid"),
            tuple(home) if home else None, params, None, f"{path.name}:1", k))
    work = v.get("work")
    if isinstance(work, dict) and "file" in work:
        source = PoiSource(path=path.parent / work["file"], format=FileFormat(work.get("format", "auto")))
    elif isinstance(work, list):
        source = PoiSource(inline=tuple(Poi(float(p[0]), float(p[1])) for p in work))
    else:
        source = mission.pois
    alloc = v.get("allocation") or {}
    return Fleet(path, str(v.get("name", path.stem)), mission, tuple(vehicles), source,
                 alloc.get("objective", "makespan"), float(alloc.get("time_limit_s", 2.0)), layer,
                 float(sep.get("horizontal_m", 15.0)), float(v.get("lost_after_s", 10.0)))


@dataclass(frozen=True)
class VehicleStart:
    name: str
    lat: float
    lon: float
    home: tuple[float, float]
    model: FlightModel
    charge_pct: float = 100.0
    reserve_pct: float = 20.0
    altitude_m: float = 30.0
    airborne: bool = False


@dataclass(frozen=True)
class Allocation:
    routes: dict[str, tuple[int, ...]]
    estimates_s: dict[str, float]
    uncovered: tuple[tuple[int, str], ...]
    makespan_s: float
    single_vehicle_s: float | None
    solve_s: float = 0.0
    notes: list[str] = field(default_factory=list)


def _route_s(s: VehicleStart, pois: Sequence[Poi], route: Sequence[int]) -> float:
    stops = [Stop(pois[i].lat, pois[i].lon, s.altitude_m) for i in route]
    return estimate_flight_s((s.lat, s.lon), stops, True, s.model)


def allocate(starts: Sequence[VehicleStart], pois: Sequence[Poi], objective: str = "makespan",
             time_limit_s: float = 2.0) -> Allocation:
    routes: dict[str, list[int]] = {s.name: [] for s in starts}
    uncovered = []
    for i in sorted(range(len(pois)), key=lambda i: math.atan2(pois[i].lat - starts[0].lat,
                                                                pois[i].lon - starts[0].lon)):
        best = None
        for s in starts:
            t = _route_s(s, pois, routes[s.name] + [i])
            if s.charge_pct - s.model.battery_pct(t) >= s.reserve_pct and (best is None or t < best[0]):
                best = (t, s.name)
        if best is None:
            uncovered.append((i, "no vehicle has the charge for it"))
        else:
            routes[best[1]].append(i)
    est = {s.name: _route_s(s, pois, routes[s.name]) for s in starts}
    single = _route_s(starts[0], pois, [i for i in range(len(pois))]) if starts else None
    return Allocation({k: tuple(v) for k, v in routes.items()}, est, tuple(uncovered),
                      max(est.values(), default=0.0), single)
