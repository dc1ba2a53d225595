"""The separation watch: which vehicle is held, when it is let go, and what is counted."""

from __future__ import annotations

from executive.fleet.positions import Position, position_of
from executive.fleet.separation import SeparationWatch, pairs

LAT, LON = -30.0720, -51.1200
M_LON = 1 / (111_320 * 0.8659)  # a metre east at this latitude, in degrees


def at(name: str, index: int, east_m: float, alt: float, airborne: bool = True) -> Position:
    return Position(name, index, LAT, LON + east_m * M_LON, alt, airborne)


def test_the_lower_priority_vehicle_is_held_and_let_go_once_clear() -> None:
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    hold, release = watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 10, 42)], {"alpha", "bravo"})
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")] and release == []
    watch.held["bravo"] = "alpha"  # the coordinator's pause was accepted
    hold, release = watch.step([at("alpha", 0, 16, 40), at("bravo", 1, 10, 42)], {"alpha", "bravo"})
    assert hold == [] and release == []  # 6 m apart: not clear yet
    hold, release = watch.step([at("alpha", 0, 40, 40), at("bravo", 1, 10, 42)], {"alpha", "bravo"})
    assert hold == [] and release == ["bravo"]
    assert watch.min_horizontal_m is not None and round(watch.min_horizontal_m) == 6
    assert watch.min_at == {"vehicles": ["alpha", "bravo"], "horizontal_m": 6.0, "vertical_m": 2.0}


def test_layers_apart_or_on_the_ground_is_no_conflict() -> None:
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    assert watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 1, 45)], {"alpha", "bravo"}) == ([], [])
    assert watch.step([at("alpha", 0, 0, 0, airborne=False), at("bravo", 1, 1, 1)], {"alpha", "bravo"}) == ([], [])
    assert pairs([at("alpha", 0, 0, 0, airborne=False), at("bravo", 1, 1, 1)]) == []


def test_adjacent_layers_flown_a_little_under_layer_m_apart_are_no_conflict() -> None:
    """ArduCopter SITL flies layers 5 m apart 4.9-5.0 m apart: no pause for that; 3.9 m is one level."""
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    assert watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 1, 44.9)], {"alpha", "bravo"}) == ([], [])
    assert watch.closest_level is None
    hold, _ = watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 1, 43.9)], {"alpha", "bravo"})
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]


def test_when_the_lower_priority_one_cannot_be_held_the_other_gives_way() -> None:
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    hold, _ = watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 3, 40)], {"alpha"})  # bravo: an emergency's
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "alpha")]


def test_position_from_the_api_telemetry() -> None:
    t = {"lat_deg": LAT, "lon_deg": LON, "alt_msl_m": 110.0, "alt_rel_m": 40.0, "armed": True, "on_ground": False}
    p = position_of("alpha", 0, t)
    assert p is not None and p.airborne and p.alt_m == 110.0
    assert position_of("alpha", 0, {"lat_deg": None, "lon_deg": None}) is None
    assert position_of("alpha", 0, dict(t, armed=False)).airborne is False  # type: ignore[union-attr]
