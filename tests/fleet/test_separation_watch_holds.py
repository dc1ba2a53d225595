"""Which vehicle the coordinator's separation watch asks to pause: never one on its way home (its mission's last
item under way), whose API refuses a pause then; the other of the pair instead (seen on ArduCopter SITL: the
lower-priority vehicle refused at every tick of its landing beside another)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

from executive.fleet.coordinator import Coordinator
from executive.fleet.vehicles import FLYING, VehicleTrack

HOME = (-30.0722, -51.1200)


class FakeApi:
    def __init__(self, asked: list[str], name: str) -> None:
        self.asked, self.name = asked, name

    def pause(self, wait_s: float = 5) -> Any:
        self.asked.append(self.name)
        return SimpleNamespace(accepted=True, reason="")


class FakeExecutive:
    def __init__(self, asked: list[str], name: str) -> None:
        self.api = FakeApi(asked, name)

    def client(self, timeout_s: float = 5.0) -> FakeApi:
        return self.api


def track(name: str, index: int, east_m: float, asked: list[str], heading_home: bool) -> VehicleTrack:
    t = VehicleTrack(name, index, FakeExecutive(asked, name))  # type: ignore[arg-type]
    t.status = FLYING
    t.state = {"telemetry": {"lat_deg": HOME[0], "lon_deg": HOME[1] + east_m / 96_000, "alt_msl_m": 50.0,
                             "armed": True, "on_ground": False},
               "progress": {"pois_total": 2, "reached": [1, 2] if heading_home else [1],
                            "next": None if heading_home else 2},
               "emergency": {"in_charge": None}}
    return t


def watched(tmp_path: Path, alpha_home: bool, bravo_home: bool) -> tuple[list[str], Coordinator]:
    asked: list[str] = []
    fleet = SimpleNamespace(horizontal_m=15.0, layer_m=5.0)
    c = Coordinator(fleet, tmp_path)
    c.tracks = [track("alpha", 0, 0.0, asked, alpha_home), track("bravo", 1, 6.0, asked, bravo_home)]
    c._separation()
    c.close()  # waits for the pause asked
    return asked, c


def test_the_lower_priority_vehicle_is_held_while_both_fly_their_pois(tmp_path: Path) -> None:
    asked, c = watched(tmp_path, alpha_home=False, bravo_home=False)
    assert asked == ["bravo"] and c.watch.held == {"bravo": "alpha"}


def test_one_on_its_way_home_is_not_asked_the_other_is_held(tmp_path: Path) -> None:
    asked, c = watched(tmp_path, alpha_home=False, bravo_home=True)
    assert asked == ["alpha"] and c.watch.held == {"alpha": "bravo"}


def test_both_on_their_way_home_neither_is_asked(tmp_path: Path) -> None:
    asked, c = watched(tmp_path, alpha_home=True, bravo_home=True)
    assert asked == [] and c.watch.held == {}
