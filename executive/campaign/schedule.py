"""Each flight of a campaign: its world and its faults, drawn from the campaign's seed and the flight's number.

A fault class is drawn for a flight with its rate (the chance that the flight has it), and then its details (the
time, the level, the length) from the same random stream, so flight N of seed S is the same flight however many
flights the campaign has and on whichever machine it runs. Times are simulated seconds from the executive's first
message (the simulator's clock starts there), spread over the flight's expected length.
"""

from __future__ import annotations

import enum
import math
import random
from dataclasses import dataclass, field
from typing import Any


class FaultClass(enum.StrEnum):
    """What can go wrong in a campaign's flight, each as the simulator's faults and parameters."""

    BATTERY = "battery"  # the charge falls below the low threshold, the critical one, or the one and then the other
    GPS = "gps"  # the fix lost in flight: ArduCopter's EKF failsafe lands 8 s later (the autopilot's own)
    OUTAGE = "outage"  # the link silent both ways, 0.5-10 s (one flight in ten: past link_lost_exit_s)
    LOSS = "loss"  # 1-20 % of the messages lost, each way
    GARBAGE = "garbage"  # 1-10 % of the autopilot's messages behind noise, or with a bit flipped
    PILOT = "pilot"  # the RC pilot switches to LOITER, and lands 10-60 s later
    PUSH = "push"  # a gust (or a GPS glitch) moves the vehicle 100-1500 m east: mostly out of the fence
    FAILSAFE = "failsafe"  # the autopilot's own battery failsafe (BATT_LOW_MAH, BATT_FS_LOW_ACT) acts first
    REFUSAL = "refusal"  # an ARM, a mode change or a MISSION_START answered TEMPORARILY_REJECTED, once or twice
    ODD_ACK = "odd_ack"  # a COMMAND_ACK with a result MAV_RESULT does not define
    NACK = "nack"  # the first upload answered with a MISSION_ACK error
    DUP = "dup"  # mission requests sent twice
    LATE = "late"  # COMMAND_ACKs held back 0.3-3 s: the command resent, an answer taken for a later one's
    DISORDER = "disorder"  # mission requests out of order: an item already sent asked for again
    WIND = "wind"  # a steady wind of 2-14 m/s from anywhere (SITL's SIM_WIND_SPD, SIM_WIND_DIR)
    REBOOT = "reboot"  # the autopilot restarts, silent 1-6 s, at any time from boot on: in the air it falls


DEFAULT_RATES: dict[FaultClass, float] = {
    FaultClass.BATTERY: 0.3, FaultClass.GPS: 0.1, FaultClass.OUTAGE: 0.2, FaultClass.LOSS: 0.2,
    FaultClass.GARBAGE: 0.1, FaultClass.PILOT: 0.1, FaultClass.PUSH: 0.1, FaultClass.FAILSAFE: 0.1,
    FaultClass.REFUSAL: 0.15, FaultClass.ODD_ACK: 0.1, FaultClass.NACK: 0.1, FaultClass.DUP: 0.1,
    FaultClass.LATE: 0.1, FaultClass.DISORDER: 0.1, FaultClass.WIND: 0.3, FaultClass.REBOOT: 0.05,
}
FAULTS_EXPECTED = ("all | none | CLASS[=RATE],... with CLASS one of " + ", ".join(c.value for c in FaultClass)
                   + " and RATE the chance a flight has it, 0 to 1")


def parse_rates(spec: str) -> dict[FaultClass, float]:
    """``--faults``: ``all`` (the default rates), ``none``, or ``battery=0.5,gps,pilot=0.2`` (a class without a
    rate takes its default; the classes not named are off). Raises ValueError naming the expected form."""
    text = spec.strip().lower()
    if text == "all":
        return dict(DEFAULT_RATES)
    if text == "none":
        return {}
    rates: dict[FaultClass, float] = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, _, rate = part.partition("=")
        try:
            kind = FaultClass(name.strip())
        except ValueError:
            raise ValueError(f"--faults {spec!r}: unknown fault class {name!r}; expected {FAULTS_EXPECTED}") from None
        try:
            value = float(rate) if rate else DEFAULT_RATES[kind]
        except ValueError:
            raise ValueError(f"--faults {spec!r}: rate {rate!r} of {name} is no number; expected "
                             f"{FAULTS_EXPECTED}") from None
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"--faults {spec!r}: rate {value:g} of {name} is outside 0 to 1")
        rates[kind] = value
    if not rates:
        raise ValueError(f"--faults {spec!r}: expected {FAULTS_EXPECTED}")
    return rates


@dataclass(frozen=True)
class MissionLimits:
    """What the drawing needs of the mission: its thresholds and its fence."""

    battery_low_pct: float = 25.0
    battery_critical_pct: float = 10.0
    max_distance_m: float = 800.0
    cruise_mps: float = 10.0
    endurance_min: float = 15.0  # PlanRoute's flight time on a full pack

    @classmethod
    def of(cls, parameters: dict[str, Any]) -> MissionLimits:
        def number(name: str, default: float) -> float:
            value = parameters.get(name)
            return float(value) if isinstance(value, (int, float)) and value > 0 else default
        return cls(number("battery_low_pct", cls.battery_low_pct),
                   number("battery_critical_pct", cls.battery_critical_pct),
                   number("max_distance_m", cls.max_distance_m), number("cruise_speed_mps", cls.cruise_mps),
                   number("endurance_min", cls.endurance_min))


@dataclass(frozen=True)
class FlightSpec:
    """One flight: the simulator's seed, home, faults and parameters, and the PoIs of a random world (None: the
    mission's own PoIs and the simulator's default home)."""

    number: int
    seed: int
    classes: tuple[str, ...]  # the fault classes this flight has
    faults: tuple[str, ...]  # the simulator's --fault specs
    params: tuple[str, ...] = ()  # the simulator's --param NAME=VALUE
    home: tuple[float, float, float] | None = None
    pois: tuple[tuple[float, float], ...] | None = None
    notes: tuple[str, ...] = field(default=())

    def sim_args(self) -> list[str]:
        """The options of ``bt-exec run --sim`` that fly this flight (with ``--sim-clock stepped``)."""
        args = ["--sim-seed", str(self.seed)]
        if self.home is not None:
            # With "=": a home south of the equator starts with "-", which argparse takes for an option.
            args.append(f"--sim-home={self.home_text()}")
        for f in self.faults:
            args += ["--sim-fault", f]
        for p in self.params:
            args += ["--sim-param", p]
        return args

    def simulator_args(self, personality: str = "ardupilot") -> list[str]:
        """The options of ``bt-exec sim`` (the simulator's own) that :meth:`sim_args` give it, for ``personality``
        (ardupilot or px4), as ``bt-exec run --sim --sim-clock stepped`` hands them on."""
        args = ["--autopilot", personality]
        for f in self.faults:
            args += ["--fault", f]
        for p in self.params:
            args += ["--param", p]
        if self.home is not None:
            args.append(f"--home={self.home_text()}")
        return [*args, "--seed", str(self.seed)]

    def home_text(self) -> str | None:
        """The home as the command line gives it (LAT,LON,ALT), or None."""
        if self.home is None:
            return None
        return ",".join(f"{v:.7f}".rstrip("0").rstrip(".") for v in self.home)

    def as_json(self) -> dict[str, Any]:
        return {"number": self.number, "seed": self.seed, "classes": list(self.classes), "faults": list(self.faults),
                "params": list(self.params), "home": list(self.home) if self.home else None,
                "pois": [list(p) for p in self.pois] if self.pois is not None else None}


def flight_seed(campaign_seed: int, number: int) -> int:
    """Flight ``number``'s own seed: the same for that flight of that campaign everywhere."""
    return random.Random(f"bt-exec campaign {campaign_seed} flight {number}").randrange(1, 2**31)


# Simulated seconds from the first message to a 3D fix (the simulator's timing for each personality), and what
# each personality cannot take: PX4's simulated pack (SIH's) has no failsafe thresholds of its own, and what PX4
# does when it loses GPS in flight was never measured on its SITL, so the simulator does nothing (a flight with a
# pilot's LOITER then hovered for ever); nor was wind, and the simulated pack drains by the clock alone.
# A real ArduCopter (SITL) takes only what can be done to it from outside: no gust's push, and its answers are its
# own (no refusal, odd or late ack, nack, or duplicated or disordered request of ours), and no reboot: ArduCopter
# refuses MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN while armed, and SITL's restart closes the relay's TCP port.
READY_S = {"ardupilot": 40.0, "px4": 2.0, "ardupilot-sitl": 40.0}
UNSUPPORTED = {"ardupilot": frozenset[FaultClass](),
               "px4": frozenset({FaultClass.FAILSAFE, FaultClass.GPS, FaultClass.WIND}),
               "ardupilot-sitl": frozenset({FaultClass.PUSH, FaultClass.REFUSAL, FaultClass.ODD_ACK,
                                            FaultClass.NACK, FaultClass.DUP, FaultClass.LATE,
                                            FaultClass.DISORDER, FaultClass.REBOOT})}


def draw(campaign_seed: int, number: int, rates: dict[FaultClass, float], limits: MissionLimits,
         random_world: bool = True, autopilot: str = "ardupilot") -> FlightSpec:
    """Flight ``number`` of the campaign seeded ``campaign_seed``, against ``autopilot``'s personality."""
    seed = flight_seed(campaign_seed, number)
    rng = random.Random(seed)
    home: tuple[float, float, float] | None = None
    pois: tuple[tuple[float, float], ...] | None = None
    length_s = 300.0  # the flagship survey's length in simulated seconds, for a mission of its own PoIs
    if random_world:
        home = (rng.uniform(-55.0, 60.0), rng.uniform(-170.0, 170.0), round(rng.uniform(0.0, 1500.0), 1))
        # Within 70 % of the fence, and less for a pack shorter than PlanRoute's default 15 minutes (SITL's 9).
        reach = 0.7 * limits.max_distance_m * min(1.0, limits.endurance_min / 15.0)
        pois = tuple(_offset(home[0], home[1], rng.uniform(30.0, reach), rng.uniform(0, 360))
                     for _ in range(rng.randint(3, 12)))
        length_s = 60.0 + _tour_m(home, pois) / limits.cruise_mps + 10.0 * len(pois)
    classes, faults, params = draw_faults(rng, rates, limits, length_s, autopilot)
    return FlightSpec(number, seed, tuple(classes), tuple(faults), tuple(params), home, pois)


def draw_faults(rng: random.Random, rates: dict[FaultClass, float], limits: MissionLimits, length_s: float,
                autopilot: str = "ardupilot") -> tuple[list[str], list[str], list[str]]:
    """One vehicle's fault classes, simulator faults and simulator parameters, drawn from ``rng`` for a flight
    of about ``length_s`` simulated seconds against ``autopilot``'s personality (a fleet's vehicles too)."""
    classes: list[str] = []
    faults: list[str] = []
    params: list[str] = []
    ready_s = READY_S[autopilot]

    def at(first: float = 0.2, last: float = 1.0) -> float:
        # After the GPS fix (40 s after the first message on ArduCopter's timing): faults fall in flight, mostly.
        return round(ready_s + rng.uniform(first, last) * length_s, 1)

    low, critical = limits.battery_low_pct, limits.battery_critical_pct
    for kind in FaultClass:  # in their fixed order: each draw comes from the same place of the stream
        if rng.random() >= rates.get(kind, 0.0) or kind in UNSUPPORTED[autopilot]:
            continue
        classes.append(kind.value)
        if kind is FaultClass.BATTERY:
            shape = rng.choice(("low", "critical", "low then critical"))
            if shape == "low":
                faults.append(f"battery:{rng.uniform(critical + 1, low - 1):.0f}@{at()}")
            elif shape == "critical":
                faults.append(f"battery:{rng.uniform(1, critical - 1):.0f}@{at()}")
            else:
                t = at(0.1, 0.6)
                faults += [f"battery:{rng.uniform(critical + 1, low - 1):.0f}@{t}",
                           f"battery:{rng.uniform(1, critical - 1):.0f}@{round(t + rng.uniform(5, 90), 1)}"]
        elif kind is FaultClass.GPS:
            faults.append(f"gps:lost@{at()}")
        elif kind is FaultClass.OUTAGE:
            seconds = rng.uniform(61.0, 90.0) if rng.random() < 0.1 else rng.uniform(0.5, 10.0)
            faults.append(f"outage:{seconds:.1f}@{at(0.0)}")
        elif kind is FaultClass.LOSS:
            faults.append(f"loss:{rng.uniform(0.01, 0.2):.3f}")
        elif kind is FaultClass.GARBAGE:
            faults.append(f"garbage:{rng.uniform(0.01, 0.1):.3f}")
        elif kind is FaultClass.PILOT:
            t = at()
            faults += [f"mode:LOITER@{t}", f"mode:LAND@{round(t + rng.uniform(10, 60), 1)}"]
        elif kind is FaultClass.PUSH:
            faults.append(f"push:{rng.uniform(100, 1500):.0f}@{at()}")
        elif kind is FaultClass.FAILSAFE:
            params += [f"BATT_LOW_MAH={rng.uniform(250, 900):.0f}", f"BATT_FS_LOW_ACT={rng.choice((1, 2))}"]
        elif kind is FaultClass.REFUSAL:
            command = rng.choice(("COMPONENT_ARM_DISARM", "DO_SET_MODE", "MISSION_START"))
            faults += [f"ack:{command}=TEMPORARILY_REJECTED"] * rng.randint(1, 2)
        elif kind is FaultClass.ODD_ACK:
            command = rng.choice(("COMPONENT_ARM_DISARM", "DO_SET_MODE", "MISSION_START"))
            faults.append(f"ack:{command}={rng.choice((42, 77, 128, 200, 255))}")  # no MAV_RESULT
        elif kind is FaultClass.NACK:
            faults.append(f"nack:{rng.choice(('error', 'invalid_sequence', 'denied', 'no_space'))}")
        elif kind is FaultClass.DUP:
            faults.append(f"dup:{rng.uniform(0.1, 0.5):.2f}")
        elif kind is FaultClass.LATE:
            faults.append(f"late:{rng.uniform(0.1, 0.5):.2f}")
        elif kind is FaultClass.DISORDER:
            faults.append(f"disorder:{rng.uniform(0.1, 0.3):.2f}")
        elif kind is FaultClass.REBOOT:
            faults.append(f"reboot:{rng.uniform(1.0, 6.0):.1f}@{rng.uniform(5.0, ready_s + length_s):.1f}")
        elif kind is FaultClass.WIND:
            params += [f"SIM_WIND_SPD={rng.uniform(2.0, 14.0):.1f}", f"SIM_WIND_DIR={rng.uniform(0.0, 360.0):.0f}"]
    return classes, faults, params


def _offset(lat: float, lon: float, distance_m: float, bearing_deg: float) -> tuple[float, float]:
    earth = 6371008.8
    b = math.radians(bearing_deg)
    dlat = distance_m * math.cos(b) / earth
    dlon = distance_m * math.sin(b) / (earth * math.cos(math.radians(lat)))
    return round(lat + math.degrees(dlat), 7), round(lon + math.degrees(dlon), 7)


def _tour_m(home: tuple[float, float, float], pois: tuple[tuple[float, float], ...]) -> float:
    """A nearest-neighbour tour from home and back: the flight's length, roughly (PlanRoute finds a shorter)."""
    from executive.mission.geodesy import distance_m
    left, here, total = list(pois), (home[0], home[1]), 0.0
    while left:
        nxt = min(left, key=lambda p: distance_m(here[0], here[1], p[0], p[1]))
        total += distance_m(here[0], here[1], nxt[0], nxt[1])
        left.remove(nxt)
        here = nxt
    return total + distance_m(here[0], here[1], home[0], home[1])
