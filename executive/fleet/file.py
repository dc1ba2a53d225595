"""The fleet file: the vehicles, the work, the allocation and the separation, all checked at once with file:line.

The base mission (``mission:``) is loaded by the project's own loader; each vehicle's parameters (the mission's,
its own over them, and its altitude layer) are bound to its tree as a mission's are, so that a vehicle's
``endurance_min: 500`` is refused at its own line of the fleet file.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from executive.autopilots.identity import Autopilot
from executive.fleet.file_checks import (
    VEHICLE_KEYS,
    VehicleApi,
    given_parameters,
    home_of,
    link_of,
    settings,
)
from executive.flight.mission_file import (
    POIS_KEYS,
    Mission,
    _bind_parameters,
    _limits,
    _load_document,
    _parse_pois,
    autopilot_port,
    load_mission,
)
from executive.mission.limits import Limits
from executive.mission.pois import PoiSource
from executive.mission.route.estimate import RouteParameters
from executive.mission.types import Poi
from executive.schema import yaml_source
from executive.schema.checker import Checker
from executive.schema.ports import Port
from executive.schema.yaml_source import Located, Problems, SchemaError
from executive.tree.loader.parse import ParseContext, parse_tree_file
from executive.tree.loader.spec import TreeSpec
from executive.tree.registry import LeafRegistry, LeafRole

FLEET_KEYS = {
    "name": "the fleet's name",
    "description": "text",
    "mission": "a mission file, relative to this file: its tree, parameters and connection settings",
    "vehicles": "a list of {name, connection | api, autopilot, sysid, home, parameters, tree}",
    "work": "exactly a mission's pois: " + POIS_KEYS["file"] + " {file: PATH, format: ...}, an inline list, "
            "or {survey: {...}}",
    "allocation": "{objective: makespan | distance, time_limit_s: S}",
    "separation": "{layer_m: M, horizontal_m: M, takeoff_limit_s: S}",
    "lost_after_s": "seconds a silent vehicle's executive or API is given before it counts as dropped out",
}
ALLOCATION_PORTS = (
    Port("objective", str, "makespan", "makespan: the last landing, soonest; distance: the shortest flying",
         choices=("makespan", "distance")),
    Port("time_limit_s", float, 1.5, "how long the solver searches", minimum=0.1, maximum=3600.0),
)
SEPARATION_PORTS = (
    Port("layer_m", float, 5.0, "between the vehicles' transit altitudes", minimum=0.0, maximum=100.0),
    Port("horizontal_m", float, 15.0, "closer than this (and within a layer): the lower priority pauses",
         minimum=0.0, maximum=10000.0),
    Port("takeoff_limit_s", float, 180.0, "a neighbour still in the way of a take-off this long (the waiting "
         "vehicle's autopilot seconds) is skipped", minimum=1.0, maximum=86400.0),
)
LOST_PORT = Port("lost_after_s", float, 10.0, "silence before a vehicle counts as dropped out", minimum=0.5,
                 maximum=3600.0)
SYSID_PORT = Port("sysid", int, None, "the system id on that connection", minimum=1, maximum=255)
NAME_FORM = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,31}$")
ALTITUDE = "altitude_m"  # the tree parameter a vehicle's layer is set on
RETURN_ALTITUDE = "return_altitude_m"  # the tree parameter of its autopilot's RTL altitude, set to its layer too
TRANSIT_LAYER = "transit_layer"  # the tree parameter that flies every leg on the layer (BuildMission's port)


@dataclass(frozen=True)
class FleetVehicle:
    name: str
    connection: str | None  # pymavlink URL, or None when `api` is given
    api: VehicleApi | None
    autopilot: Autopilot
    sysid: int | None
    home: tuple[float, float, float] | None
    parameters: dict[str, Any]  # the base mission's parameters with this vehicle's overrides and its layer
    tree: Path | None  # its own tree file, or None for the mission's
    where: str  # "fleet.yaml:7", for messages
    index: int  # its position in the file: its layer, its priority (lower index = higher)
    given: dict[str, Any] = field(default_factory=dict, compare=False)  # the parameters as a mission file says
    mission: Mission | None = field(default=None, compare=False, repr=False)  # its own mission, as loaded

    def route_parameters(self) -> RouteParameters:
        """What its PlanRoute plans with (its endurance, reserve, speeds, layer, end): worked out once, from its
        mission as loaded (the coordinator asks at every separation step for each silent or ended vehicle; each
        answer resolves the whole tree)."""
        known: RouteParameters | None = self.__dict__.get("_route_parameters")
        if known is not None:
            return known
        assert self.mission is not None
        params = self.mission.parameters_of(LeafRole.PLAN_ROUTE)
        route = RouteParameters(altitude_m=float(self.parameters.get(ALTITUDE, 30.0))) if params is None \
            else RouteParameters.from_ports(params)
        object.__setattr__(self, "_route_parameters", route)  # frozen: its mission is not changed once loaded
        return route

    def limits(self) -> Limits:
        """Where its own mission lets a PoI be flown (its parameters: its max_distance_m, its ceiling, its layer;
        the mission's fence zones), as its loader, PlanRoute and the API's add PoIs check a PoI."""
        assert self.mission is not None
        return _limits(self.mission)._replace(fence=self.mission.geofence)


@dataclass(frozen=True)
class Fleet:
    path: Path
    name: str
    mission: Mission  # the base mission, loaded by the project's own loader
    vehicles: tuple[FleetVehicle, ...]
    work: PoiSource  # a mission's PoiSource: .load() gives the PoIs (or the survey grid)
    objective: str  # "makespan" | "distance"
    time_limit_s: float
    layer_m: float
    horizontal_m: float
    lost_after_s: float
    description: str = ""
    takeoff_limit_s: float = 180.0  # take-offs in turn: a neighbour in the way this long is skipped
    layers: Layers | None = None  # how the vehicles' layers were made (lifted over the work's level?)

    def mission_document(self, vehicle: FleetVehicle, pois: Sequence[Poi]) -> dict[str, Any]:
        """That vehicle's own mission file (a YAML-able dict, paths absolute): the base mission with the vehicle's
        parameters, layer and tree, and `pois:` inline. The coordinator writes it and runs `bt-exec run` on it."""
        from executive.fleet.documents import vehicle_document
        return vehicle_document(self.mission.path, f"{self.name}: {vehicle.name}",
                                f"{vehicle.name}'s part of fleet {self.path.name} ({len(pois)} PoIs), from the "
                                f"mission {self.mission.path.name}", vehicle.tree, vehicle.autopilot.value,
                                vehicle.connection, vehicle.sysid, vehicle.given, pois)

    def vehicle(self, name: str) -> FleetVehicle:
        for v in self.vehicles:
            if v.name == name:
                return v
        raise KeyError(name)


def load_fleet(path: str | Path, registry: LeafRegistry | None = None) -> Fleet:
    """The fleet file read and checked whole (raises the project's Problems, each with file:line and the
    expected form). ``registry``: the leaves its trees are built from (default: ours and the installed
    plugins', as the CLI's)."""
    path = Path(path)
    if registry is None:
        from executive.flight.leaves import leaves
        registry = leaves()
    checker = Checker()
    doc = yaml_source.load(path)
    if not checker.mapping(doc, f"fleet file {path.name}", FLEET_KEYS, required=("name", "mission", "vehicles",
                                                                                 "work")):
        checker.raise_if_any()
    v = doc.value
    name = v["name"].value
    if not isinstance(name, str) or not name.strip():
        checker.error(v["name"].loc, "name must be a non-empty string")
    mission, mission_doc = _base_mission(v["mission"], path, registry, checker)
    allocation = settings(v.get("allocation"), "allocation", ALLOCATION_PORTS, checker)
    separation = settings(v.get("separation"), "separation", SEPARATION_PORTS, checker)
    lost = checker.setting(v, LOST_PORT)
    work = _parse_pois(v["work"], path, checker)
    levels: tuple[float, ...] = ()
    if work is not None and not checker.errors:
        levels = work_levels(work, _load_document(work, v["work"], checker))
    vehicles: list[FleetVehicle] = []
    node = v["vehicles"]
    if not node.is_list or not node.value:
        checker.error(node.loc, f"vehicles must be a list of {{{', '.join(VEHICLE_KEYS)}}}, one or more")
    layers = Layers(separation["layer_m"], len(node.value) if node.is_list else 0, levels)
    if node.is_list and node.value and mission is not None:
        for index, entry in enumerate(node.value):
            vehicle = _vehicle(entry, index, path, mission, mission_doc, layers, registry, checker)
            if vehicle is not None:
                vehicles.append(vehicle)
        _one_each(vehicles, checker)
        _apart(vehicles, separation["layer_m"], checker)
    checker.raise_if_any()
    assert mission is not None and work is not None
    desc = v.get("description")
    return Fleet(path, name, mission, tuple(vehicles), work, allocation["objective"], allocation["time_limit_s"],
                 separation["layer_m"], separation["horizontal_m"], lost, desc.value if desc else "",
                 separation["takeoff_limit_s"], layers)


def is_fleet_file(path: str | Path) -> bool:
    """A YAML file with a top-level ``vehicles:`` (what ``check``, ``plan`` and ``render`` tell it by)."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml") or not path.is_file():
        return False
    try:
        doc = yaml_source.load(path)
    except Problems:
        return False
    return doc.is_map and "vehicles" in doc.value


def _base_mission(node: Located, path: Path, registry: LeafRegistry,
                  checker: Checker) -> tuple[Mission | None, Located | None]:
    if not isinstance(node.value, str):
        checker.error(node.loc, "mission must be the path of a mission file, relative to this file")
        return None, None
    mission_path = path.parent / node.value
    if not mission_path.exists():
        checker.error(node.loc, f"mission file {node.value} does not exist (looked for {mission_path})")
        return None, None
    try:
        return load_mission(mission_path, registry), yaml_source.load(mission_path)
    except Problems as exc:
        checker.errors.extend(SchemaError(e.loc, f"{e.message} (the mission of {node.loc})") for e in exc.errors)
        return None, None


def work_levels(work: PoiSource, document: Any) -> tuple[float, ...]:
    """The altitudes the work is flown at, where it says its own: a survey's ``altitude_m``, the PoIs' ``alt``
    (a PoI of none is flown on its vehicle's layer)."""
    if work.survey is not None:
        return (float(work.survey.altitude_m),)
    pois = document.pois if document is not None else ()
    return tuple(sorted({float(p.alt) for p in pois if p.alt is not None}))


@dataclass(frozen=True)
class Layers:
    """The fleet's transit altitudes: vehicle k at ``base + k x layer_m``, where the base is the mission's
    ``altitude_m``, lifted where a layer would be on the work's own level (``levels``, closer than level_m):
    a vehicle transiting there crosses the others' work on their level, through their survey bands, where only
    the separation watch, pausing one, keeps them apart (fleet campaign seed 7, mission 53: alpha's layer at the
    survey's 40 m, it flew on at bravo, paused in its band, to within 8.9 m). Lifted, to the lowest
    ``level + layer_m`` above the mission's altitude with no layer on a work level: every layer over the work,
    each vehicle coming down to its work only over it."""

    layer_m: float
    count: int  # the vehicles of the file, each with its place
    levels: tuple[float, ...] = ()

    def _on_work(self, base: float) -> bool:
        from executive.fleet.positions import level_m
        return any(abs(base + k * self.layer_m - w) < level_m(self.layer_m)
                   for k in range(self.count) for w in self.levels)

    def base(self, altitude_m: float) -> float:
        """Where the lowest layer is, for a mission flown at ``altitude_m``."""
        if not self.layer_m or not self._on_work(altitude_m):
            return altitude_m
        for candidate in sorted(w + self.layer_m for w in self.levels if w + self.layer_m > altitude_m):
            if not self._on_work(candidate):
                return candidate
        return max(self.levels) + self.layer_m  # never reached: above every level, no layer is on one

    def of(self, altitude_m: float, index: int) -> float:
        return self.base(altitude_m) + index * self.layer_m

    def how(self, altitude_m: float, index: int) -> str:
        """How vehicle ``index``'s layer was made, for a message."""
        base = self.base(altitude_m)
        lifted = f" lifted to {base:g} m, a layer_m over the work's level" if base != altitude_m else ""
        return f"altitude_m {altitude_m:g}{lifted} + {index} x layer_m {self.layer_m:g}"


def _vehicle(node: Located, index: int, path: Path, mission: Mission, mission_doc: Located | None,
             layers: Layers, registry: LeafRegistry, checker: Checker) -> FleetVehicle | None:
    where = f"{node.loc.file}:{node.loc.line}"
    if not checker.mapping(node, f"vehicle {index + 1}", VEHICLE_KEYS, required=("name",)):
        return None
    v = node.value
    before = len(checker.errors)
    name = v["name"].value
    if not isinstance(name, str) or not NAME_FORM.match(name):
        checker.error(v["name"].loc, f"vehicle name {name!r}: expected {VEHICLE_KEYS['name']}, at most 32")
    connection, api = link_of(v, node, path, checker)
    autopilot = checker.setting(v, autopilot_port()) if "autopilot" in v else mission.autopilot.value
    sysid = checker.setting(v, SYSID_PORT)
    home = home_of(v.get("home"), checker)
    tree = mission.tree
    tree_path = None
    if "tree" in v:
        tree_node = v["tree"]
        if not isinstance(tree_node.value, str) or not (path.parent / tree_node.value).exists():
            checker.error(tree_node.loc, f"tree must be a tree file, relative to {path.name} (looked for "
                                         f"{path.parent / str(tree_node.value)})")
            return None
        tree_path = (path.parent / tree_node.value).resolve()
        own = parse_tree_file(tree_path, ParseContext(registry, checker, ()), None)
        if own is None:
            return None
        tree = own
    given = given_parameters(mission_doc, v.get("parameters"), node, checker)
    if given is None or len(checker.errors) != before:
        return None
    own_altitude = v.get("parameters") is not None and v["parameters"].is_map and ALTITUDE in v["parameters"].value
    values, layered = _layered(tree, given, None if own_altitude else index, layers, node, registry, checker)
    if values is None:
        return None
    own_mission = dataclasses.replace(mission, tree=tree, parameters=values, autopilot=Autopilot(autopilot))
    ceiling = _limits(own_mission).max_altitude_m
    altitude = values.get(ALTITUDE)
    if ceiling is not None and isinstance(altitude, (int, float)) and altitude > ceiling:
        base = mission.parameters.get(ALTITUDE)
        how = "its own altitude_m" if own_altitude or not isinstance(base, (int, float)) \
            else layers.how(float(base), index)
        checker.error(node.loc, f"vehicle {name}'s layer is {altitude:g} m ({how}), above its max_altitude_m "
                                f"{ceiling:g}: lower altitude_m or layer_m, or raise max_altitude_m")
        return None
    return FleetVehicle(name, connection, api, Autopilot(autopilot), sysid, home, values, tree_path, where, index,
                        layered, own_mission)


def _layered(tree: TreeSpec, given: Located, index: int | None, layers: Layers, node: Located,
             registry: LeafRegistry, checker: Checker) -> tuple[dict[str, Any] | None, dict[str, Any]]:
    """The parameters bound to the tree with the vehicle's layer on its ``altitude_m``, and as a file says them
    (``index`` None: its own altitude_m is its layer)."""
    scratch = Checker()
    values = _bind_parameters(tree, given, given, scratch, registry)
    if scratch.errors:
        checker.errors.extend(scratch.errors)
        return None, {}
    plain = given.plain()
    setting: dict[str, float | bool] = {}
    altitude = values.get(ALTITUDE)
    if index is not None and layers.layer_m and (index or (isinstance(altitude, (int, float))
                                                           and layers.base(float(altitude)) != altitude)):
        if ALTITUDE not in tree.parameters or not isinstance(altitude, (int, float)):
            checker.error(node.loc, f"the fleet's layers set the tree's parameter {ALTITUDE!r}, which "
                                    f"{tree.path.name} does not declare")
            return None, {}
        setting[ALTITUDE] = layers.of(float(altitude), index)
    layer = setting.get(ALTITUDE, values.get(ALTITUDE))
    # Every RTL of the vehicle (an emergency's, its mission's last item, its autopilot's failsafe) climbs to its
    # layer before it flies home, where the tree lets the autopilot's RTL altitude be set and the file does not.
    if RETURN_ALTITUDE in tree.parameters and RETURN_ALTITUDE not in plain and isinstance(layer, (int, float)):
        setting[RETURN_ALTITUDE] = float(layer)
    # And every leg of its mission on its layer, down to the work's altitude only over the work (the PoI, the
    # survey's run): a vehicle leaves its layer only there, at its take-off and at its landing.
    if TRANSIT_LAYER in tree.parameters and TRANSIT_LAYER not in plain:
        setting[TRANSIT_LAYER] = True
    if setting:
        plain.update(setting)
        at = {name: given.key_locs.get(name, given.loc) for name in setting}
        layered = Located({**given.value, **{n: Located(v, at[n]) for n, v in setting.items()}}, given.loc,
                          {**given.key_locs, **at})
        values = _bind_parameters(tree, layered, layered, checker, registry)
    return values, plain


def _apart(vehicles: Sequence[FleetVehicle], layer_m: float, checker: Checker) -> None:
    """Every two vehicles' transit altitudes at least ``layer_m`` apart (a vehicle's own altitude_m is its layer)."""
    for k, vehicle in enumerate(vehicles):
        for other in vehicles[:k]:
            a, b = vehicle.parameters.get(ALTITUDE), other.parameters.get(ALTITUDE)
            if isinstance(a, (int, float)) and isinstance(b, (int, float)) and abs(a - b) < layer_m - 1e-9:
                checker.error(vehicle.where, f"vehicle {vehicle.name} transits at {a:g} m and {other.name} at "
                                             f"{b:g} m ({other.where}): less than layer_m {layer_m:g} apart")


def _one_each(vehicles: Sequence[FleetVehicle], checker: Checker) -> None:
    """No name twice; on one connection (or api), no system id twice and none left unsaid."""
    names: dict[str, FleetVehicle] = {}
    links: dict[str, list[FleetVehicle]] = {}
    for vehicle in vehicles:
        if vehicle.name in names:
            checker.error(vehicle.where, f"vehicle {vehicle.name!r} is named twice (first at "
                                         f"{names[vehicle.name].where})")
        names.setdefault(vehicle.name, vehicle)
        link = vehicle.connection or (vehicle.api.url if vehicle.api else "")
        links.setdefault(link, []).append(vehicle)
    for link, on in links.items():
        if len(on) < 2:
            continue
        if on[0].api is not None:
            checker.error(on[1].where, f"vehicles {on[0].name} and {on[1].name} name one api, {link}: each "
                                       f"vehicle's executive has its own")
            continue
        seen: dict[int | None, FleetVehicle] = {}
        for vehicle in on:
            other = seen.get(vehicle.sysid)
            if vehicle.sysid is None or (other is not None and other.sysid is None):
                checker.error(vehicle.where, f"vehicles share connection {link}: each needs its own sysid")
                break
            if other is not None:
                checker.error(vehicle.where, f"vehicles {other.name} and {vehicle.name} have one system id, "
                                             f"{vehicle.sysid}, on one connection {link} (first at {other.where})")
            seen.setdefault(vehicle.sysid, vehicle)
