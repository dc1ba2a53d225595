"""After --attach, a survivor is planned with what its pack has shown since its mission first flew, as the first
coordinator planned it: that record (its autopilot's clock and charge then) is kept in the run folder."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from executive.fleet.coordinator import Coordinator
from executive.fleet.vehicles import FLYING, VehicleTrack
from executive.mission.route.estimate import RouteParameters

ROUTE = RouteParameters(altitude_m=40.0, endurance_min=15.0, battery_reserve_pct=20.0)


def _fleet(folder: Path) -> SimpleNamespace:
    vehicles = [SimpleNamespace(name="alpha", index=0, route_parameters=lambda: ROUTE, mission=None,
                                parameters={"altitude_m": 40.0})]
    return SimpleNamespace(name="one", path=folder / "fleet.yaml", horizontal_m=15.0, layer_m=5.0,
                           vehicles=vehicles)


def _flying(c: Coordinator, clock: float, charge: float) -> VehicleTrack:
    t = next(t for t in c.tracks if t.name == "alpha")
    t.state = {"telemetry": {"autopilot_time_s": clock, "battery_remaining_pct": charge, "armed": True}}
    return t


def test_an_attached_coordinator_plans_a_survivor_with_the_pack_it_has_shown(tmp_path: Path) -> None:
    first = Coordinator(_fleet(tmp_path), tmp_path)
    first.pois, first.homes, first.plan, first.released_at = [], {"alpha": (-30.072, -51.12)}, {"routes": {}}, 1.0
    alpha = VehicleTrack("alpha", 0, None, status=FLYING)
    first.tracks = [alpha]
    first.mission_first["alpha"] = (1000.0, 100.0)  # its mission first flew on a full pack
    _flying(first, 1300.0, 50.0)  # half the pack in 300 s: a 10-minute pack, not the 15 planned
    shown = first._route_in_flight(first.fleet.vehicles[0])
    assert abs(shown.endurance_min - 10.0) < 1e-6
    first.save()
    first.close()

    again = Coordinator(_fleet(tmp_path), tmp_path)
    again.restore()
    assert again.mission_first == {"alpha": (1000.0, 100.0)}
    _flying(again, 1360.0, 40.0)  # 60 s after the attach: 360 s flown, 60 % used
    assert abs(again._route_in_flight(again.fleet.vehicles[0]).endurance_min - 10.0) < 1e-6
    again.close()
