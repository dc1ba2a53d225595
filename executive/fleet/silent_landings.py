"""Landing beside a silent vehicle: how long a survivor waits for one it cannot hear.

Landings in turn hold a vehicle on its way home on its layer while another is in the way of its descent
(executive.fleet.landings). A silent vehicle (executive.fleet.reckoning) is only presumed there: last seen held, it
is presumed to hover where it was for what its charge had left of its pack, then to come down there. The waiting
vehicle's own pack is no presumption: it is read four times a second. So a vehicle waits for a silent one until
the first of

- the silent one's pack is spent (its reckoning then has it on the ground: it holds nobody), and
- its own charge is down to what it must keep: the higher of its plan's ``battery_reserve_pct`` and its in-flight
  check's reserve (``battery_low_pct`` + 5 %, executive.mission.changes), with the descent from its layer on top.

At that point it **lands anyway**, logged as such (``landing_anyway``): it is no longer held for that vehicle,
neither to land in turn nor by the separation watch on the way down. Waiting on would only hand it to its own
battery_low emergency a few per cent later, at the same landing point, without a word in the coordinator's log
and as a drop-out (exit 1) where it had flown its whole share.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from executive.mission.route.estimate import RouteParameters
from executive.tree.registry import LeafRole

IN_FLIGHT_RESERVE_PCT = 5.0  # above battery_low_pct: the reserve its own check of an in-flight change keeps
LOW_PCT = 25.0  # battery_low_pct where its mission does not say (the BatteryLow leaf's default)

Say = Callable[..., Any]  # FleetLog.write(kind, message, **fields)


def floor_pct(vehicle: Any) -> float:
    """The charge ``vehicle`` (executive.fleet.file.Vehicle) lands anyway at, rather than wait on for a silent
    vehicle over its landing point: its reserve, and the share of its pack the descent from its layer takes."""
    route: RouteParameters = vehicle.route_parameters()
    changes = vehicle.mission.parameters_of(LeafRole.CHANGES) if vehicle.mission is not None else None
    low = float((changes or {}).get("battery_low_pct", LOW_PCT))
    descent_s = route.altitude_m / max(0.3, route.descent_speed_mps)
    return max(route.battery_reserve_pct, low + IN_FLIGHT_RESERVE_PCT) \
        + 100.0 * descent_s / max(60.0, route.endurance_min * 60.0)


@dataclass
class SilentLandings:
    """The vehicles that land anyway beside a silent one: (vehicle, the silent one), once a tick (``step``)."""

    anyway: set[tuple[str, str]] = field(default_factory=set)

    def step(self, waiting: Mapping[str, str], silent: set[str], charges: Mapping[str, float | None],
             floors: Callable[[str], float], say: Say) -> set[tuple[str, str]]:
        """``waiting``: each vehicle held to land -> the one it waits for; ``silent``: the vehicles reckoned,
        not heard; ``charges``: each vehicle's battery_remaining_pct now; ``floors``: each one's floor_pct."""
        for name, other in waiting.items():
            if other not in silent or (name, other) in self.anyway:
                continue
            charge = charges.get(name)
            if charge is None or charge < 0:  # (-1: its autopilot does not report it)
                continue
            floor = floors(name)
            if charge <= floor:
                self.anyway.add((name, other))
                say("landing_anyway", f"{name} lands anyway beside {other}, unheard and presumed over its landing "
                    f"point: its charge {charge:.0f} % is down to the {floor:.0f} % it keeps for its reserve and "
                    f"descent", vehicle=name, other=other, charge_pct=round(charge, 1), floor_pct=round(floor, 1))
        return self.anyway
