"""Mission files: name, tree, PoIs, parameters, connection and the top-level settings, all checked at once.

A mission holds its tree (a tree file, :mod:`executive.tree.loader`) and builds it, so it sits above the tree
layer; the sections that are the mission's own are :mod:`executive.mission.sections`."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path
from typing import Any

from executive.autopilots.identity import Autopilot
from executive.autopilots.registry import autopilot_names
from executive.mavlink.link_config import CONNECTION_PORTS, LinkConfig, url_problem
from executive.mission.fence import AutopilotFence, Geofence
from executive.mission.files import FORMATS, FileFormat, MissionDocument
from executive.mission.files.checks import Limits, check_document
from executive.mission.limits import Point, altitude_problem
from executive.mission.pois import PoiSource, parse_inline
from executive.mission.sections.fence import (
    AUTOPILOT_FENCE_PORT,
    FENCE_KEYS,
    RALLY_EXPECTED,
    geofence_of,
    parse_fence,
    parse_rally,
)
from executive.mission.types import PoiUse
from executive.schema import yaml_source
from executive.schema.checker import Checker
from executive.schema.ports import Port, PortError
from executive.schema.yaml_source import Loc, Located, Problems, SchemaError
from executive.tree.loader.build import bind_leaf, build_tree, check_build, resolved
from executive.tree.loader.keys import check_keys
from executive.tree.loader.node_kinds import Behaviour
from executive.tree.loader.packaged import packaged
from executive.tree.loader.parameters import resolve
from executive.tree.loader.parse import LEAVES_EXPECTED, ParseContext, load_tree, parse_tree_file, take_leaves
from executive.tree.loader.spec import TreeSpec, copy_spec
from executive.tree.outcome import StopAction
from executive.tree.registry import LeafRegistry, LeafRole

TICK_HZ_PORT = Port("tick_hz", float, 10.0, "tree ticks per second", minimum=0.1, maximum=1000)






@dataclass
class Mission:
    path: Path
    name: str
    description: str
    tree: TreeSpec
    pois: PoiSource
    parameters: dict[str, Any]
    connection: LinkConfig
    tick_hz: float
    registry: LeafRegistry
    autopilot: Autopilot = Autopilot.ANY  # checked against the HEARTBEAT before anything is sent
    document: MissionDocument | None = None  # the PoI file as read and checked at load
    notes: tuple[str, ...] = ()  # what `check` tells about the PoI file (points merged, rows not used)
    on_stop: StopAction = StopAction.CONTINUE
    geofence: Geofence = Geofence()  # one fence for the guard and the autopilot
    autopilot_fence: AutopilotFence = AutopilotFence.ENABLE

    def build(self) -> Behaviour:
        return build_tree(self.tree, self.parameters, self.registry)

    def stop_action(self) -> Behaviour | None:
        """The leaf that carries out ``on_stop`` (None for ``continue``): the one declaring its role."""
        role = STOP_ROLES.get(self.on_stop)
        kind = self.registry.for_role(role) if role else None
        return self.registry[kind](name=f"on_stop {self.on_stop}") if kind else None

    def parameters_of(self, role: LeafRole) -> dict[str, Any] | None:
        """The parameters bound to the first leaf of the tree that declares ``role``, or None."""
        for name, params in self.leaves():
            if role in self.registry.roles(name):
                return params
        return None

    def leaves(self) -> Iterator[tuple[str, dict[str, Any]]]:
        """(leaf name, parameters bound to its ports) of every leaf, as the tree resolves them."""
        root = resolved(self.tree, self.parameters, self.registry)
        for node in root.walk():
            if node.is_leaf:
                yield node.kind, bind_leaf(node, self.registry)


MISSION_KEYS = {
    "name": "the mission's name",
    "description": "text",
    "tree": "a tree file, relative to this file",
    "pois": "{file: PATH, format: " + "|".join(FORMATS) + ", use: pois|mission} "
            "or a list of [lat, lon] / {lat, lon, alt, hold_s, name, photo}",
    "parameters": "values for the tree's parameters",
    "connection": "{url, baud, source_system, source_component, target_system, link_timeout_s, connect_timeout_s}",
    "tick_hz": "ticks per second (default 10)",
    "autopilot": "ardupilot | px4 | any (default any): the autopilot this mission is for",
    "on_stop": "continue | rtl | land (default continue): what SIGINT/SIGTERM does to a flying vehicle",
    "fence": FENCE_KEYS["zones"] + " under zones:, and action: " + FENCE_KEYS["action"],
    "rally": RALLY_EXPECTED + ", a list",
    "autopilot_fence": "enable | upload | off (default enable): what bt-exec may do to the autopilot's own fence",
    "leaves": LEAVES_EXPECTED,
}


def autopilot_port() -> Port:
    """A mission's ``autopilot:``: a registered flavour's name, or any."""
    return Port("autopilot", str, Autopilot.ANY.value, "the autopilot this mission is for",
                choices=(*autopilot_names(), Autopilot.ANY.value))


ON_STOP_PORT = Port("on_stop", str, StopAction.CONTINUE.value, "what stopping bt-exec does to a flying vehicle",
                    choices=tuple(a.value for a in StopAction))


STOP_ROLES = {StopAction.RTL: LeafRole.STOP_RTL, StopAction.LAND: LeafRole.STOP_LAND}


def load_mission(path: Path | str, registry: LeafRegistry) -> Mission:
    path = packaged(path) or Path(path)
    checker = Checker()
    doc = yaml_source.load(path)
    if doc.is_map and "root" in doc.value and "tree" not in doc.value:
        checker.error(doc.loc, f"{path.name} is a tree file (it has 'root'); a mission needs 'tree', 'name' and 'pois'")
        checker.raise_if_any()
    # Unknown keys are reported with everything else; only a missing required key stops here.
    if not checker.mapping(doc, f"mission {path.name}", MISSION_KEYS, required=("name", "tree", "pois")):
        checker.raise_if_any()
    v = doc.value
    name = v["name"].value
    if not isinstance(name, str) or not name.strip():
        checker.error(v["name"].loc, "name must be a non-empty string")
    take_leaves(v.get("leaves"), path, registry, checker)
    tree = None
    tree_clean = False
    tree_node = v["tree"]
    if not isinstance(tree_node.value, str):
        checker.error(tree_node.loc, "tree must be the path of a tree file")
    else:
        tree_path = path.parent / tree_node.value
        if not tree_path.exists():
            checker.error(tree_node.loc, f"tree file {tree_node.value} does not exist (looked for {tree_path})")
        else:
            before_tree = len(checker.errors)
            tree = parse_tree_file(tree_path, ParseContext(registry, checker, ()), None)
            tree_clean = len(checker.errors) == before_tree
    pois = _parse_pois(v["pois"], path, checker)
    connection = _parse_connection(v.get("connection"), checker)
    if "autopilot_fence" in v and isinstance(v["autopilot_fence"].value, bool):
        # YAML 1.1 reads a bare off / on as a boolean: autopilot_fence: off means "off".
        v["autopilot_fence"].value = "off" if v["autopilot_fence"].value is False else "enable"
    tick_hz, autopilot, on_stop, autopilot_fence = (
        checker.setting(v, port) for port in (TICK_HZ_PORT, autopilot_port(), ON_STOP_PORT, AUTOPILOT_FENCE_PORT))
    shapes, action = parse_fence(v.get("fence"), checker)
    rally = parse_rally(v.get("rally"), checker)
    values: dict[str, Any] = {}
    if tree is not None:
        values = _bind_parameters(tree, v.get("parameters"), doc, checker, registry, tree_clean)
    checker.raise_if_any()
    assert tree is not None and pois is not None
    desc = v.get("description")
    mission = Mission(path, name, desc.value if desc else "", tree, pois, values, connection, tick_hz, registry,
                      Autopilot(autopilot), on_stop=StopAction(on_stop),
                      autopilot_fence=AutopilotFence(autopilot_fence))
    document = _load_document(pois, v["pois"], checker)
    bound = list(mission.leaves())
    limits = _limits(mission, bound)
    _return_above_ceiling(mission, bound, limits, v.get("parameters"), doc, checker)
    mission.geofence = geofence_of(shapes, rally, action, document, limits.max_distance_m, limits.max_altitude_m)
    if mission.geofence.shapes and find_spec("shapely") is None:
        at = v["fence"].loc if "fence" in v else v["pois"].loc
        checker.error(at, "fence zones are flown around with shapely, which is not installed: "
                          "pip install 'bt-exec[fence]' (or .venv/bin/pip install shapely)")
    if document is not None:
        limits = limits._replace(fence=mission.geofence)
        if pois.survey is not None:  # every grid point flies at the survey's altitude: one error, at its line
            survey = Point(0.0, 0.0, pois.survey.altitude_m, "survey")
            high = altitude_problem(survey, limits)
            if high:
                checker.error(pois.survey.altitude_where or v["pois"].loc, high)
                limits = limits._replace(max_altitude_m=None)
        errors, notes = check_document(document, pois.use, limits)
        checker.errors.extend(errors)
        mission.document, mission.notes = document, tuple(notes)
    checker.raise_if_any()
    # Every leaf's own checks, as its construction would run them, before anything connects.
    check_build(mission.tree, mission.parameters, registry)
    return mission


def _bind_parameters(tree: TreeSpec, node: Located | None, doc: Located, checker: Checker,
                     registry: LeafRegistry, tree_clean: bool = True) -> dict[str, Any]:
    """The mission's parameters bound to the tree's, and each leaf's ports checked with them: unless the tree
    or the parameters themselves have errors (their echoes would bury them), whatever else of the mission is
    wrong, so that one run says every error."""
    before = len(checker.errors)
    values: dict[str, Any] = {}
    locs: dict[str, Loc] = {}
    given: dict[str, Located] = {}
    if node is not None:
        if not node.is_map:
            checker.error(node.loc, "parameters must be a mapping of name: value")
        else:
            given = node.value
    for key, value in given.items():
        decl = tree.parameters.get(key)
        assert node is not None
        loc = node.key_locs[key]
        if decl is None:
            declared = ", ".join(tree.parameters) or "none"
            checker.error(loc, f"parameter {key!r} is not declared by tree {tree.path.name} (it takes: {declared})")
            continue
        if decl.type is None:
            continue  # its declaration is already reported
        try:
            values[key] = Port(key, decl.type).check(value.plain())
            locs[key] = value.loc
        except PortError as exc:
            checker.error(value.loc, str(exc))
    for name, decl in tree.parameters.items():
        if name in values or name in given:
            continue
        if decl.required:
            where = node.loc if node is not None else doc.loc
            type_name = decl.type.__name__ if decl.type else "?"
            checker.error(where, f"missing parameter {name!r} ({type_name}) for tree "
                                 f"{tree.path.name} (declared at {decl.loc})")
        else:
            values[name] = decl.default
    if tree_clean and len(checker.errors) == before:
        root = copy_spec(tree.root)
        resolve(root, values, checker, registry, locs)
        if len(checker.errors) == before:
            check_keys(root, registry, checker, tree.inputs)
    return values


POIS_KEYS = {"file": "a PoI or mission file, relative to the mission",
             "format": " | ".join(FORMATS),
             "use": "pois (take the file's waypoints as PoIs) | mission (upload the file's own items)",
             "survey": "a lawn-mower grid over a polygon: {area: {file: PATH} | [[lat, lon], ...], altitude_m, "
                       "camera: {...} | spacing_m and trigger_distance_m, angle_deg, turnaround_m, ...}"}


def _parse_pois(node: Located, mission_path: Path, checker: Checker) -> PoiSource | None:
    if node.is_list:
        pois, errors = parse_inline(node)
        checker.errors.extend(errors)
        return PoiSource(inline=tuple(pois))
    if node.is_map and "survey" in node.value:
        from executive.mission.sections.survey import parse_survey
        if not checker.mapping(node, "pois", {"survey": POIS_KEYS["survey"]}):
            return None
        return parse_survey(node.value["survey"], mission_path, checker)
    if not checker.mapping(node, "pois", {**POIS_KEYS, "format": " | ".join(FORMATS)}, required=("file",)):
        return None
    values = {}
    for key, port in (("format", Port("format", str, FileFormat.AUTO.value, choices=tuple(FORMATS))),
                      ("use", Port("use", str, PoiUse.POIS.value, choices=tuple(PoiUse)))):
        try:
            values[key] = port.check(node.value[key].value) if key in node.value else port.default
        except PortError as exc:
            checker.error(node.value[key].loc, f"pois {exc}")
            return None
    file_node = node.value["file"]
    if not isinstance(file_node.value, str):
        checker.error(file_node.loc, "pois file must be a path string")
        return None
    path = mission_path.parent / file_node.value
    source = PoiSource(path=path, format=values["format"], use=PoiUse(values["use"]))
    if not path.exists():
        checker.error(file_node.loc, f"PoI file {file_node.value} does not exist (looked for {source.path})")
    return source


def _load_document(source: PoiSource, node: Located, checker: Checker) -> MissionDocument | None:
    """The PoI source read now, so that ``check`` finds what a flight would."""
    if source.path is not None and not source.path.exists():
        return None
    try:
        return source.load()
    except Problems as exc:
        at = node.value["file"].loc if node.is_map and "file" in node.value else node.loc
        checker.errors.extend(SchemaError(e.loc, f"{e.message} (pois at {at})") for e in exc.errors)
        return None


def _limits(mission: Mission, bound: list[tuple[str, dict[str, Any]]] | None = None) -> Limits:
    """The mission's altitude and geofence, from the leaves that declare them by role: the cruise altitude of
    the mission's builder (else the route's), the fence leaf's ceiling, and the nearer of the fence leaf's and
    the route's distance limits (0 is "off" for both)."""
    bound = list(mission.leaves()) if bound is None else bound

    def port(role: LeafRole, name: str) -> float | None:
        values = [params[name] for leaf, params in bound if role in mission.registry.roles(leaf)
                  and isinstance(params.get(name), (int, float)) and params[name] > 0]
        return min(values) if values else None

    altitude = port(LeafRole.BUILD_MISSION, "altitude_m") or port(LeafRole.PLAN_ROUTE, "altitude_m")
    distances = [d for d in (port(LeafRole.GEOFENCE, "max_distance_m"), port(LeafRole.PLAN_ROUTE, "max_distance_m"))
                 if d is not None]
    return Limits(altitude, port(LeafRole.GEOFENCE, "max_altitude_m"), min(distances) if distances else None)


def _return_above_ceiling(mission: Mission, bound: list[tuple[str, dict[str, Any]]], limits: Limits,
                          given: Located | None, document: Located, checker: Checker) -> None:
    """An RTL altitude set above the fence's ceiling: every RTL from below it would climb through the fence."""
    altitude = next((params.get("altitude_m") for leaf, params in bound
                     if LeafRole.RETURN_ALTITUDE in mission.registry.roles(leaf)), None)
    if limits.max_altitude_m is None or not isinstance(altitude, (int, float)) or altitude <= limits.max_altitude_m:
        return
    at = given.key_locs.get("return_altitude_m", given.loc) if given is not None and given.is_map else document.loc
    checker.error(at, f"the RTL altitude {altitude:g} m is above the geofence ceiling max_altitude_m "
                      f"{limits.max_altitude_m:g} m: every RTL from below it would climb through the fence; lower "
                      f"return_altitude_m, or raise max_altitude_m")


def _parse_connection(node: Located | None, checker: Checker) -> LinkConfig:
    settings = LinkConfig()
    if node is None:
        return settings
    ports = {p.name: p for p in CONNECTION_PORTS}
    if not checker.mapping(node, "connection", {p.name: p.expected() for p in CONNECTION_PORTS}):
        return settings
    for key, value in node.value.items():
        if key not in ports or (value.value is None and ports[key].default is None):
            continue
        try:
            setattr(settings, key, ports[key].check(value.value))
        except PortError as exc:
            checker.error(value.loc, str(exc))
            continue
        problem = url_problem(settings.url) if key == "url" else None
        if problem:
            checker.error(value.loc, f"url: {problem}")
    return settings


def load_any(path: Path | str, registry: LeafRegistry) -> Mission | TreeSpec:
    """A mission or a tree file, told apart by their keys (``tree`` vs ``root``). Either may be a packaged one
    (:mod:`executive.tree.loader.packaged`) where no such file is here."""
    path = packaged(path) or Path(path)
    doc = yaml_source.load(path)
    if doc.is_map and "root" in doc.value and "tree" not in doc.value:
        return load_tree(path, registry)
    return load_mission(path, registry)
