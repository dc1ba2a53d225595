"""``bt-exec fleet --sim N``: each vehicle on its own built-in simulator.

Vehicle k (1..N) is simulated by its own ``bt-exec run --sim`` with MAVLink system id k, a home a few metres from
the mission's (never where the mission's fence forbids a take-off), its own personality and only the faults that
name it (``K:KIND:VALUE[@T]``, or ``K:EVENT[@T]`` such as ``2:battery_low@60``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from executive.mission.fence import EARTH_RADIUS_M, Geofence
from executive.mission.limits import takeoff_problem

AUTOPILOTS = ("ardupilot", "px4")
SPACING_M = 8.0  # between neighbouring homes: apart on the ground, close enough to share one take-off field
# Where the homes may go, tried in turn: a line through the mission's home along these bearings (degrees from
# north), then a ring around it; the first layout whose every home the fence allows is taken.
LINE_BEARINGS_DEG = (90.0, 0.0, 45.0, 135.0)


# What a user writes for a drop-out, beside the simulator's own KIND:VALUE[@T]: the event by its name, its value
# taken from that vehicle's own thresholds (the tree's battery_low_pct, battery_critical_pct).
SHORTHANDS = {
    "battery_low": "the charge falls below its battery_low_pct (midway to battery_critical_pct)",
    "battery_critical": "the charge falls below its battery_critical_pct (to half of it)",
    "gps_lost": "its GPS fix is lost (gps:lost)",
}


def _form(n: int) -> str:
    return f"K:KIND:VALUE[@T] or K:EVENT[@T], K the vehicle (1 to {n}, or its name), EVENT {' | '.join(SHORTHANDS)}"


def fleet_fault(spec: str, n: int, names: Sequence[str] = (),
                thresholds: Sequence[dict[str, Any]] = ()) -> tuple[int, str]:
    """``K:KIND:VALUE[@T]`` or ``K:EVENT[@T]`` -> (K, ``KIND:VALUE[@T]``), the fault checked as the simulator
    checks it. K is the vehicle's number (1..n) or its name (``names``, in order); EVENT a SHORTHANDS name, its
    value from that vehicle's ``thresholds`` (its parameters). Raises ValueError naming the fault and what was
    expected."""
    from executive.sim.faults import parse_fault
    head, sep, fault = spec.partition(":")
    head = head.strip()
    example = f"e.g. 2:battery:20@60 or {names[1] if len(names) > 1 else 2}:battery_low@60"
    if not sep or not (head.isdigit() or head in names):
        if not sep and _event(spec)[0] in SHORTHANDS:
            raise ValueError(f"--sim-fault {spec!r}: which vehicle? expected {_form(n)}; {example}")
        known = f" ({', '.join(names)})" if names else ""
        raise ValueError(f"--sim-fault {spec!r}: expected {_form(n)}{known}; {example}")
    k = int(head) if head.isdigit() else list(names).index(head) + 1
    if not 1 <= k <= n:
        raise ValueError(f"--sim-fault {spec!r}: vehicle {k} is not in the fleet (vehicles 1 to {n})")
    event, at = _event(fault)
    if event in SHORTHANDS:
        fault = _shorthand(spec, event, at, thresholds[k - 1] if len(thresholds) >= k else {})
    elif event.replace("-", "_") in SHORTHANDS or event.lower() in SHORTHANDS:
        raise ValueError(f"--sim-fault {spec!r}: did you mean {event.replace('-', '_').lower()}? expected {_form(n)}")
    try:
        parse_fault(fault)
    except ValueError as exc:
        raise ValueError(f"--sim-fault {spec!r}: {exc}; a fleet takes {_form(n)}") from None
    return k, fault


def _event(fault: str) -> tuple[str, str]:
    """``battery_low@60`` -> (``battery_low``, ``@60``)."""
    name, sep, t = fault.partition("@")
    return name.strip(), f"@{t.strip()}" if sep else ""


def _shorthand(spec: str, event: str, at: str, parameters: dict[str, Any]) -> str:
    """The simulator's fault for EVENT on a vehicle of these parameters."""
    if event == "gps_lost":
        return f"gps:lost{at}"
    low, critical = parameters.get("battery_low_pct"), parameters.get("battery_critical_pct")
    if not isinstance(critical, (int, float)) or (event == "battery_low" and not isinstance(low, (int, float))):
        raise ValueError(f"--sim-fault {spec!r}: that vehicle's tree has no battery_low_pct and "
                         f"battery_critical_pct to take {event} from: give the charge, K:battery:PCT@T")
    pct = critical / 2 if event == "battery_critical" else (float(low) + critical) / 2  # type: ignore[arg-type]
    return f"battery:{pct:g}{at}"


def personalities(n: int, autopilots: Sequence[str]) -> list[str]:
    """Each vehicle's simulator personality: one for all, or one per vehicle (``any`` flies as ArduCopter)."""
    wanted = [("ardupilot" if a == "any" else a) for a in (autopilots or ["ardupilot"])]
    for a in wanted:
        if a not in AUTOPILOTS:
            raise ValueError(f"autopilot {a!r}: the simulator is one of {', '.join(AUTOPILOTS)} (or any)")
    if len(wanted) == 1:
        return wanted * n
    if len(wanted) != n:
        raise ValueError(f"{len(wanted)} autopilots for {n} simulated vehicles: expected one for all, or one each")
    return wanted


def _moved(home: tuple[float, float, float], east_m: float, north_m: float) -> tuple[float, float, float]:
    lat, lon, alt = home
    return (lat + math.degrees(north_m / EARTH_RADIUS_M),
            lon + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat)))), alt)


def _layouts(n: int, spacing_m: float) -> list[list[tuple[float, float]]]:
    """(east, north) offsets of the n homes, in the order they are tried."""
    out = []
    for bearing in LINE_BEARINGS_DEG:
        b = math.radians(bearing)
        out.append([((k - (n - 1) / 2) * spacing_m * math.sin(b), (k - (n - 1) / 2) * spacing_m * math.cos(b))
                    for k in range(n)])
    if n > 1:  # a ring, neighbours spacing_m apart along its chords
        radius = spacing_m / (2 * math.sin(math.pi / n)) if n > 2 else spacing_m / 2
        out.append([(radius * math.sin(2 * math.pi * k / n), radius * math.cos(2 * math.pi * k / n))
                    for k in range(n)])
    return out


def simulated_homes(n: int, home: tuple[float, float, float], geofence: Geofence | None = None,
                    spacing_m: float = SPACING_M) -> list[tuple[float, float, float]]:
    """The n vehicles' homes (degrees, degrees, metres MSL): ``spacing_m`` apart around ``home``, each one a place
    the mission's fence lets a flight start from. Raises ValueError when no layout tried is allowed."""
    if n < 1:
        raise ValueError(f"--sim {n}: expected at least one vehicle")
    last = None
    for offsets in _layouts(n, spacing_m):
        homes = [_moved(home, east, north) for east, north in offsets]
        last = next((p for p in (takeoff_problem(h[:2], geofence, home[:2]) for h in homes) if p), None)
        if last is None:
            return homes
    raise ValueError(f"no place for {n} simulated homes {spacing_m:g} m apart around {home[0]:.7f}, "
                     f"{home[1]:.7f}: {last}")


def simulated_runs(n: int, faults: Sequence[str], home: tuple[float, float, float], autopilots: Sequence[str],
                   speedup: float, geofence: Geofence | None = None, spacing_m: float = SPACING_M,
                   names: Sequence[str] = (), thresholds: Sequence[dict[str, Any]] = ()) -> list[list[str]]:
    """For each vehicle k = 1..n: the extra `bt-exec run` arguments that fly it on its own simulator
    (--sim --sim-home ... --sim-autopilot ... --sim-fault ... and the system id), faults `K:KIND:VALUE[@T]` given to
    vehicle K only. Raises ValueError (clear text) for a fault naming no vehicle.

    ``autopilots``: one personality for all, or one per vehicle (empty: ArduCopter). ``geofence``: the mission's,
    whose exclusion zones (and outside of its inclusion zones) no home may be in. ``names`` and ``thresholds``:
    each vehicle's name and parameters, for faults that name a vehicle by its name or an event (fleet_fault)."""
    kinds = personalities(n, autopilots)
    mine: dict[int, list[str]] = {k: [] for k in range(1, n + 1)}
    for spec in faults:
        k, fault = fleet_fault(spec, n, names, thresholds)
        mine[k].append(fault)
    runs = []
    for k, (lat, lon, alt) in enumerate(simulated_homes(n, home, geofence, spacing_m), start=1):
        args = ["--sim", f"--sim-home={lat:.7f},{lon:.7f},{alt:g}",  # "=": a home south of the equator is "-..."
                "--sim-autopilot", kinds[k - 1], "--sim-sysid", str(k), "--speedup", f"{speedup:g}"]
        runs.append(args + [f"--sim-fault={f}" for f in mine[k]])
    return runs
