"""Each mission of a fleet campaign: its world, drawn from the campaign's seed and the mission's number.

A world is a whole fleet file (FLEET34.md): 2 to 8 vehicles taking off near each other, each an ArduCopter or a
PX4, over 5 to 60 PoIs or a survey area; each vehicle's own faults from the single-vehicle classes
(executive.campaign.schedule), and the fleet's faults on top: a drop-out at a random moment (battery, link lost,
pilot, executive killed, API silent), two drop-outs seconds apart, the coordinator killed and started again, a
vehicle pushed towards another. Mission N of seed S is the same world whatever the campaign's size.

Times: a simulator fault's are the simulator's (from the executive's first message: the GPS fix comes 40 s later on
ArduCopter's timing, 2 s on PX4's); a fleet fault's are from the fleet's release, which comes once every vehicle
has its fix.
"""

from __future__ import annotations

import json
import math
import random
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from executive.campaign.schedule import (
    DEFAULT_RATES,
    FAULTS_EXPECTED,
    READY_S,
    FaultClass,
    MissionLimits,
    _offset,
    _tour_m,
    draw_faults,
    parse_rates,
)

FLEET_FILE = "fleet.yaml"
FLEET_FAULTS = ("executive_killed", "api_silent", "coordinator_restart")  # FleetFault.kind
NAMES = ("alpha", "bravo", "charlie", "delta", "echo", "foxtrot", "golf", "hotel")
PERSONALITIES = ("ardupilot", "px4")
# What a fleet's vehicle is not given: the classes that set the simulator's parameters (bt-exec fleet --sim hands
# each vehicle its faults only), and those each vehicle's own campaign covers better alone.
NOT_FOR_FLEETS = frozenset({FaultClass.FAILSAFE, FaultClass.WIND})
VEHICLE_SHARE = 0.3  # each vehicle's chance of a class: the single flight's rate times this (a fleet has 2-8)
DROPOUT_KINDS = ("battery", "link", "pilot", "executive_killed", "api_silent")
FLEET_RATES = {"dropout": 0.5, "two_dropouts": 0.15, "coordinator_restart": 0.1, "push_towards": 0.1}
FLEET_FAULTS_EXPECTED = (FAULTS_EXPECTED + "; and the fleet's: " + ", ".join(FLEET_RATES)
                         + " (all: the vehicles' classes at " + f"{VEHICLE_SHARE:g}" + " of their single-flight rates)")
RELEASE_SLACK_S = 5.0  # after the last vehicle's fix: the fleet's release, roughly


@dataclass(frozen=True)
class FleetFault:
    """A fault of the fleet's, beyond each vehicle's simulator faults (FLEET34.md)."""

    kind: str  # executive_killed | api_silent | coordinator_restart
    at_s: float  # simulated seconds from the fleet's release
    vehicle: str | None  # the vehicle's name (None for coordinator_restart)
    duration_s: float = 0.0  # api_silent: how long; coordinator_restart: until the new one attaches


@dataclass(frozen=True)
class FleetWorld:
    campaign_seed: int
    number: int
    fleet_document: dict[str, Any]  # a whole fleet file as loaded YAML; its mission: an absolute path
    personalities: dict[str, str] = field(default_factory=dict)  # vehicle name -> ardupilot | px4
    sim_faults: dict[str, list[str]] = field(default_factory=dict)  # vehicle name -> KIND:VALUE[@T] faults
    fleet_faults: list[FleetFault] = field(default_factory=list)

    def write(self, folder: Path) -> Path:
        """``fleet.yaml`` (its work inline, its mission by absolute path) and ``world.json`` into ``folder``."""
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "world.json").write_text(json.dumps(self.as_json(), indent=1) + "\n")
        path = folder / FLEET_FILE
        path.write_text(yaml.safe_dump(self.fleet_document, sort_keys=False), encoding="utf-8")
        return path

    def as_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def of_json(cls, data: dict[str, Any]) -> FleetWorld:
        return cls(int(data["campaign_seed"]), int(data["number"]), data["fleet_document"],
                   dict(data["personalities"]), {k: list(v) for k, v in data["sim_faults"].items()},
                   [FleetFault(**f) for f in data["fleet_faults"]])

    def homes(self) -> dict[str, tuple[float, float, float]]:
        return {v["name"]: (float(v["home"][0]), float(v["home"][1]), float(v["home"][2]))
                for v in self.fleet_document["vehicles"]}

    def index_of(self, name: str) -> int:
        """The vehicle's number, 1..N, as ``bt-exec fleet --sim-fault K:...`` names it."""
        return [v["name"] for v in self.fleet_document["vehicles"]].index(name) + 1


@dataclass(frozen=True)
class BaseFleet:
    """The campaign's fleet file: its mission, separation, allocation and lost_after_s (the vehicles and work
    of each world are drawn)."""

    path: Path
    document: dict[str, Any]
    mission_path: Path
    parameters: dict[str, Any]  # the base mission's
    home: tuple[float, float, float]  # its first vehicle's (or the simulator's default)
    fenced: bool  # the mission has fence zones: the world stays at its home, its PoIs inside them
    geofence: Any = field(default=None, compare=False)

    @classmethod
    def read(cls, path: Path) -> BaseFleet:
        """The fleet file, loaded and checked as ``bt-exec fleet`` loads it (raises Problems, file:line)."""
        from executive.fleet.file import load_fleet
        from executive.schema import yaml_source
        from executive.sim.vehicle_model import Config
        fleet = load_fleet(path)
        document = yaml_source.load(path).plain()
        first = fleet.vehicles[0].home or (Config.home_lat, Config.home_lon, Config.home_alt_msl)
        parameters = dict(yaml_source.load(fleet.mission.path).plain().get("parameters") or {})
        return cls(path.resolve(), document, fleet.mission.path.resolve(), parameters,
                   (float(first[0]), float(first[1]), float(first[2])), bool(fleet.mission.geofence.shapes),
                   fleet.mission.geofence)


def parse_fleet_rates(spec: str) -> tuple[dict[FaultClass, float], dict[str, float]]:
    """``--faults`` of a fleet campaign: the vehicles' classes (as a flight campaign's) and the fleet's
    (dropout, two_dropouts, coordinator_restart, push_towards). ``all``: the fleet's rates and the vehicles' at
    VEHICLE_SHARE of theirs. Raises ValueError naming the expected form."""
    text = spec.strip().lower()
    if text == "all":
        return ({k: round(v * VEHICLE_SHARE, 3) for k, v in DEFAULT_RATES.items() if k not in NOT_FOR_FLEETS},
                dict(FLEET_RATES))
    if text == "none":
        return {}, {}
    fleet: dict[str, float] = {}
    rest = []
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, _, rate = part.partition("=")
        if name.strip() not in FLEET_RATES:
            rest.append(part)
            continue
        try:
            value = float(rate) if rate else FLEET_RATES[name.strip()]
        except ValueError:
            raise ValueError(f"--faults {spec!r}: rate {rate!r} of {name} is no number; expected "
                             f"{FLEET_FAULTS_EXPECTED}") from None
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"--faults {spec!r}: rate {value:g} of {name} is outside 0 to 1")
        fleet[name.strip()] = value
    vehicles = parse_rates(",".join(rest)) if rest else {}
    unfit = sorted(k.value for k in vehicles if k in NOT_FOR_FLEETS)
    if unfit:
        raise ValueError(f"--faults {spec!r}: {', '.join(unfit)} set the simulator's parameters, which a fleet's "
                         f"vehicles are not given; expected {FLEET_FAULTS_EXPECTED}")
    return vehicles, fleet


def world_seed(campaign_seed: int, number: int) -> str:
    return f"bt-exec fleet campaign {campaign_seed} mission {number}"


def draw_world(campaign_seed: int, number: int, base_fleet: BaseFleet,
               rates: dict[FaultClass, float] | None = None,
               fleet_rates: dict[str, float] | None = None, vehicles: int | None = None) -> FleetWorld:
    """Mission ``number`` of the fleet campaign seeded ``campaign_seed`` over ``base_fleet`` (default rates: the
    ``all`` of :func:`parse_fleet_rates`; ``vehicles``: so many, not 2 to 8)."""
    return draw_mission(campaign_seed, number, base_fleet, rates, fleet_rates, vehicles)[0]


def draw_mission(campaign_seed: int, number: int, base: BaseFleet, rates: dict[FaultClass, float] | None = None,
                 fleet_rates: dict[str, float] | None = None,
                 vehicles: int | None = None, only: str | None = None) -> tuple[FleetWorld, list[str]]:
    """The world and its fault classes (each vehicle's as ``NAME:CLASS``, the fleet's by name). ``only``: every
    vehicle that personality (a world of ArduCopters for ArduCopter SITL), the rest of the world as drawn."""
    from executive.fleet.simulated import simulated_homes
    from executive.mission.limits import takeoff_problem
    if rates is None or fleet_rates is None:
        default_vehicle, default_fleet = parse_fleet_rates("all")
        rates = default_vehicle if rates is None else rates
        fleet_rates = default_fleet if fleet_rates is None else fleet_rates
    rng = random.Random(world_seed(campaign_seed, number))
    limits = MissionLimits.of(base.parameters)
    n = rng.randint(2, 8)
    n = n if vehicles is None else vehicles
    separation = dict(base.document.get("separation") or {})
    horizontal_m = float(separation.get("horizontal_m", 15.0))
    if base.fenced:
        center = base.home
    else:
        center = (rng.uniform(-55.0, 60.0), rng.uniform(-170.0, 170.0), round(rng.uniform(0.0, 1500.0), 1))
    # Apart by more than horizontal_m: the vehicles climb out together at the release.
    spacing = rng.uniform(1.5, 3.0) * max(horizontal_m, 1.0)
    homes = simulated_homes(n, center, base.geofence if base.fenced else None, spacing)
    names = list(NAMES[:n])
    kinds = {name: rng.choice(PERSONALITIES) for name in names}  # drawn whatever ``only``: the rest stays the same
    if only is not None:
        kinds = dict.fromkeys(names, only)
    spread = max(math.dist((0, 0), (0, (n - 1) / 2 * spacing)), 0.0)
    reach = max(60.0, 0.7 * limits.max_distance_m * min(1.0, limits.endurance_min / 15.0) - spread)

    def inside(lat: float, lon: float) -> bool:
        return not base.fenced or takeoff_problem((lat, lon), base.geofence, center[:2]) is None

    work: Any
    if rng.random() < 0.25:
        side = rng.uniform(60.0, min(250.0, reach))
        middle = _offset(center[0], center[1], rng.uniform(0.0, reach - side * 0.75), rng.uniform(0, 360))
        corners = [_offset(middle[0], middle[1], side / 2 * math.sqrt(2), b) for b in (45, 135, 225, 315)]
        spacing_m = round(rng.uniform(20.0, 45.0), 1)
        work = {"survey": {"area": [list(c) for c in corners], "altitude_m": float(base.parameters.get(
            "altitude_m", 40)), "spacing_m": spacing_m, "trigger_distance_m": round(spacing_m * 0.8, 1),
            "angle_deg": round(rng.uniform(0, 180)), "photos": "none"}}
        pois = tuple((c[0], c[1]) for c in corners)
    else:
        count = rng.randint(5, min(60, 10 + 8 * n))
        drawn: list[tuple[float, float]] = []
        while len(drawn) < count:
            p = _offset(center[0], center[1], rng.uniform(30.0, reach), rng.uniform(0, 360))
            if inside(*p):
                drawn.append(p)
        pois = tuple(drawn)
        work = [[lat, lon] for lat, lon in pois]
    length_s = 60.0 + _tour_m(center, pois) / limits.cruise_mps / n + 10.0 * len(pois) / n
    release = max(READY_S[k] for k in kinds.values()) + RELEASE_SLACK_S
    classes: list[str] = []
    sim_faults: dict[str, list[str]] = {}
    for k, name in enumerate(names):
        vrng = random.Random(f"{world_seed(campaign_seed, number)} vehicle {k + 1}")
        mine = {c: r for c, r in rates.items() if c not in NOT_FOR_FLEETS}
        own, faults, _ = draw_faults(vrng, mine, limits, length_s, kinds[name])
        sim_faults[name] = faults
        classes += [f"{name}:{c}" for c in own]
    fleet_faults: list[FleetFault] = []
    lost_after = float(base.document.get("lost_after_s", 10.0))

    def dropout(name: str, t: float) -> str:
        kind = rng.choice(DROPOUT_KINDS)
        sim_t = round(release + t, 1)
        if kind == "battery":
            low, critical = limits.battery_low_pct, limits.battery_critical_pct
            pct = rng.uniform(critical + 1, low - 1) if rng.random() < 0.7 else rng.uniform(1, critical - 1)
            sim_faults[name].append(f"battery:{pct:.0f}@{sim_t}")
        elif kind == "link":
            sim_faults[name].append(f"outage:{rng.uniform(lost_after + 5, 90.0):.1f}@{sim_t}")
        elif kind == "pilot":
            sim_faults[name] += [f"mode:LOITER@{sim_t}", f"mode:LAND@{round(sim_t + rng.uniform(10, 60), 1)}"]
        elif kind == "executive_killed":
            fleet_faults.append(FleetFault(kind, round(t, 1), name))
        else:
            fleet_faults.append(FleetFault(kind, round(t, 1), name, round(rng.uniform(lost_after + 2, 60.0), 1)))
        return kind

    u = rng.random()
    if u < fleet_rates.get("dropout", 0.0):
        name = rng.choice(names)
        classes.append(f"dropout:{dropout(name, rng.uniform(0.1, 0.8) * length_s)}")
    elif u < fleet_rates.get("dropout", 0.0) + fleet_rates.get("two_dropouts", 0.0):
        first, second = rng.sample(names, 2)
        t = rng.uniform(0.1, 0.7) * length_s
        kinds_two = (dropout(first, t), dropout(second, t + rng.uniform(0.5, 5.0)))
        classes.append("two_dropouts:" + "+".join(kinds_two))
    if rng.random() < fleet_rates.get("coordinator_restart", 0.0):
        fleet_faults.append(FleetFault("coordinator_restart", round(rng.uniform(0.05, 0.8) * length_s, 1), None,
                                       round(rng.uniform(1.0, 20.0), 1)))
        classes.append("coordinator_restart")
    if rng.random() < fleet_rates.get("push_towards", 0.0):
        a, b = rng.sample(range(n), 2)
        north, east = _north_east(homes[a], homes[b])
        bearing = math.degrees(math.atan2(east, north)) % 360
        metres = rng.uniform(0.5, 1.5) * math.hypot(north, east)
        at = round(release + rng.uniform(0.1, 0.8) * length_s, 1)
        sim_faults[names[a]].append(f"push:{metres:.0f}/{bearing:.0f}@{at}")
        classes.append("push_towards")
    document = _document(base, names, kinds, homes, work)
    world = FleetWorld(campaign_seed, number, document, kinds, sim_faults,
                       sorted(fleet_faults, key=lambda f: f.at_s))
    return world, classes


def _north_east(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float]:
    from executive.sim.geometry import ne_to
    return ne_to(a[0], a[1], b[0], b[1])


def _document(base: BaseFleet, names: list[str], kinds: dict[str, str],
              homes: list[tuple[float, float, float]], work: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {"name": f"{base.document.get('name') or base.path.stem}: a campaign's world",
                           "mission": str(base.mission_path), "vehicles": []}
    for k, (name, home) in enumerate(zip(names, homes), start=1):
        doc["vehicles"].append({"name": name, "connection": f"udpin:0.0.0.0:{14550 + k}", "autopilot": kinds[name],
                                "sysid": k, "home": [round(home[0], 7), round(home[1], 7), round(home[2], 1)]})
    doc["work"] = work
    for key in ("allocation", "separation", "lost_after_s"):
        if key in base.document:
            doc[key] = base.document[key]
    return doc
