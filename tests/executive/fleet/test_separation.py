"""The separation watch: which vehicle is held, when it is let go, and what is counted."""

from __future__ import annotations

from executive.fleet.positions import Position, position_of
from executive.fleet.separation import Pair, SeparationWatch, pairs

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


def test_a_pair_closing_in_is_held_where_it_will_be_by_the_time_a_pause_stops_it() -> None:
    # Fleet campaign seed 7, missions 4 and 15: held at 15.x m, braking, they came within 14.6 and 14.8 m.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    assert watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 30, 42)], both, now=0.0) == ([], [])
    assert watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 27.5, 42)], both, now=0.5) == ([], [])  # 5 m/s
    hold, _ = watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 24.5, 42)], both, now=1.1)
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]
    assert hold[0].closing_mps > 4.5 and hold[0].horizontal_m > 15  # 24.5 m apart: 14.5 m two seconds on
    watch.held["bravo"] = "alpha"
    # Held, 19 m apart (past horizontal_m x 1.2) with alpha still coming: not clear.
    assert watch.step([at("alpha", 0, 5, 40), at("bravo", 1, 24, 42)], both, now=2.0) == ([], [])
    # Alpha has passed and goes on away: clear.
    watch.step([at("alpha", 0, 40, 40), at("bravo", 1, 24, 42)], both, now=3.0)
    assert watch.step([at("alpha", 0, 46, 40), at("bravo", 1, 24, 42)], both, now=4.0) == ([], ["bravo"])


def test_a_pair_holding_its_distance_or_without_a_clock_is_held_only_within_horizontal_m() -> None:
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    for k in range(4):  # 16 m apart, side by side
        assert watch.step([at("alpha", 0, 10 * k, 40), at("bravo", 1, 10 * k + 16, 42)], both, now=k * 0.5) \
            == ([], [])
    fresh = SeparationWatch(horizontal_m=15, layer_m=5)
    assert fresh.step([at("alpha", 0, 0, 40), at("bravo", 1, 16, 42)], both) == ([], [])
    assert fresh.step([at("alpha", 0, 0, 40), at("bravo", 1, 14.9, 42)], both)[0]


def test_a_climb_towards_the_others_layer_is_seen_before_it_reaches_it() -> None:
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    assert watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 5, 50)], both, now=0.0) == ([], [])
    hold, _ = watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 5, 48.5)], both, now=0.5)  # 3 m/s down to it
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")] and hold[0].climbing_mps > 2.5


def test_of_a_pair_on_one_level_the_one_climbing_away_goes_on_and_the_other_is_held() -> None:
    # Fleet campaign seed 1, mission 15: charlie, climbing to its layer 1 m above bravo, was held there (a pause
    # stops a climb) and stayed on bravo's level while bravo climbed on to its layer and flew to within 8.8 m.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    assert watch.step([at("alpha", 0, 0, 44.0), at("bravo", 1, 25, 43.0)], both, now=0.0) == ([], [])
    hold, _ = watch.step([at("alpha", 0, 0, 44.2), at("bravo", 1, 22, 44.5)], both, now=0.6)  # bravo up 2.5 m/s
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "alpha")]  # alpha (first in the file) held
    # One descending onto the other's level is not leaving it: it is the one held.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    watch.step([at("alpha", 0, 0, 44.0), at("bravo", 1, 25, 48.0)], both, now=0.0)
    hold, _ = watch.step([at("alpha", 0, 0, 44.0), at("bravo", 1, 22, 46.5)], both, now=0.6)
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]


def test_a_climb_too_slow_to_leave_the_level_in_time_is_held_as_before() -> None:
    # Found in review: bravo climbing 1.2 m/s, 0.5 m above a hovering alpha and closing at 6 m/s, would still be
    # on alpha's level when they met: bravo is held, not alpha.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    watch.step([at("alpha", 0, 0, 44.0), at("bravo", 1, 22, 43.8)], both, now=0.0)
    hold, _ = watch.step([at("alpha", 0, 0, 44.0), at("bravo", 1, 18.4, 44.5)], both, now=0.6)
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]


def test_one_climbing_in_place_through_the_others_level_goes_on_and_the_one_flying_at_it_is_held() -> None:
    # Fleet campaign seed 7, missions 138 and 198: bravo, climbing at its home through alpha's 40 m layer, was held
    # there (a pause stops the climb, and it closed nothing: alpha did the closing) and alpha flew past at 9.0 m.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    assert watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 30, 37.0)], both, now=0.0) == ([], [])
    hold, _ = watch.step([at("alpha", 0, 5, 40), at("bravo", 1, 30, 38.25)], both, now=0.5)  # 10 m/s; up 2.5 m/s
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "alpha")]
    # The same column still under the level (6 m below, coming up into it): held there, out of the level.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 30, 32.75)], both, now=0.0)
    hold, _ = watch.step([at("alpha", 0, 5, 40), at("bravo", 1, 30, 34.0)], both, now=0.5)
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]
    # Alpha cannot be held (an emergency's): bravo is, as before.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    watch.step([at("alpha", 0, 0, 40), at("bravo", 1, 30, 37.0)], {"bravo"}, now=0.0)
    hold, _ = watch.step([at("alpha", 0, 5, 40), at("bravo", 1, 30, 38.25)], {"bravo"}, now=0.5)
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]


M_LAT = 1 / 111_195.0  # a metre north, in degrees


def ne(name: str, index: int, north_m: float, east_m: float, alt: float = 40.0) -> Position:
    return Position(name, index, LAT + north_m * M_LAT, LON + east_m * M_LON, alt, True)


def way(north_m: float, east_m: float) -> tuple[float, float]:
    return LAT + north_m * M_LAT, LON + east_m * M_LON


def test_one_held_is_let_go_only_once_the_pair_no_longer_closes_in_at_the_speed_it_was_held_at() -> None:
    # Fleet campaign seed 7, mission 30: bravo held 37 m from charlie (hovering, its pilot's) closing 12.4 m/s, let
    # go a second later (stopped, it closed in no more) three times over, and held again at 15.5 m: 15.0 m.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"bravo", "charlie"}
    watch.step([ne("bravo", 1, 0, 0), ne("charlie", 2, 0, 50)], both, now=0.0)
    hold, _ = watch.step([ne("bravo", 1, 0, 0), ne("charlie", 2, 0, 37)], both, now=1.0)  # charlie at 13 m/s
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "charlie")] and hold[0].closing_mps > 12
    watch.took(hold[0])
    for k in range(2, 6):  # charlie stopped, bravo hovering: not clear, though they close in no more
        assert watch.step([ne("bravo", 1, 0, 0), ne("charlie", 2, 0, 36)], both, now=float(k)) == ([], [])
    watch.step([ne("bravo", 1, 0, 0), ne("charlie", 2, 0, 36)], both, now=6.0)
    # bravo flies away from it at 14 m/s: clear.
    assert watch.step([ne("bravo", 1, 0, -14), ne("charlie", 2, 0, 36)], both, now=7.0) == ([], ["charlie"])


def test_of_a_pair_the_one_whose_way_runs_past_the_other_is_held_and_the_other_goes_on() -> None:
    # alpha flies east through where bravo is; bravo flies north, away from alpha's line. Holding bravo (the
    # lower priority) would leave it standing in alpha's way.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    ways = {"alpha": way(0, 200), "bravo": way(200, 12)}
    hold, _ = watch.step([ne("alpha", 0, 0, 0), ne("bravo", 1, 0, 12)], both, ways=ways)
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "alpha")]
    # Without ways, or bravo's way back across alpha's: the order of the file.
    hold, _ = SeparationWatch(15, 5).step([ne("alpha", 0, 0, 0), ne("bravo", 1, 0, 12)], both)
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]
    hold, _ = SeparationWatch(15, 5).step([ne("alpha", 0, 0, 0), ne("bravo", 1, 0, 12)], both,
                                          ways={"alpha": way(0, 200), "bravo": way(0, -200)})
    assert [(p.first.name, p.second.name) for p in hold] == [("alpha", "bravo")]


def test_one_held_in_the_others_way_has_the_other_held_too_and_the_one_whose_way_is_clear_goes_on() -> None:
    # Fleet campaign seed 7, mission 36: bravo held 52 m from alpha, alpha flew on through where bravo held to
    # 10.6 m. Now alpha is held too; bravo, whose way turns off alpha's line, goes on; alpha once clear.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    both = {"alpha", "bravo"}
    watch.took(Pair(ne("alpha", 0, 0, 0), ne("bravo", 1, 0, 52), 52.0, 0.0))
    ways = {"alpha": way(0, 300), "bravo": way(200, 60)}
    watch.step([ne("alpha", 0, 0, 10), ne("bravo", 1, 0, 52)], both, now=0.0, ways=ways)
    hold, release = watch.step([ne("alpha", 0, 0, 22), ne("bravo", 1, 0, 52)], both, now=1.0, ways=ways)
    assert [(p.first.name, p.second.name) for p in hold] == [("bravo", "alpha")] and release == []
    watch.took(hold[0])
    hold, release = watch.step([ne("alpha", 0, 0, 26), ne("bravo", 1, 0, 52)], both, now=2.0, ways=ways)
    assert hold == [] and release == ["bravo"]
    watch.let_go("bravo")
    # bravo gone north off alpha's line: alpha clear.
    watch.step([ne("alpha", 0, 0, 26), ne("bravo", 1, 30, 55)], both, now=3.0, ways=ways)
    assert watch.step([ne("alpha", 0, 0, 26), ne("bravo", 1, 45, 57)], both, now=4.0, ways=ways) == ([], ["alpha"])
    # Head on, each one's way through the other: no pause parts them (that needs one sent to another level). bravo
    # stays held and alpha is not held for it: never both held for ever, hovering until their packs run low.
    watch = SeparationWatch(horizontal_m=15, layer_m=5)
    head_on = {"alpha": way(0, 300), "bravo": way(0, -300)}
    watch.took(Pair(ne("alpha", 0, 0, 0), ne("bravo", 1, 0, 52), 52.0, 0.0))
    watch.step([ne("alpha", 0, 0, 10), ne("bravo", 1, 0, 52)], both, now=0.0, ways=head_on)
    assert watch.step([ne("alpha", 0, 0, 22), ne("bravo", 1, 0, 52)], both, now=1.0, ways=head_on) == ([], [])
    # Both held all the same (alpha's way turned at it after its hold): the lower priority goes on, never both at
    # once (nor neither, for ever).
    watch.took(Pair(ne("bravo", 1, 0, 52), ne("alpha", 0, 0, 22), 30.0, 0.0))
    assert watch.step([ne("alpha", 0, 0, 22), ne("bravo", 1, 0, 52)], both, now=2.0, ways=head_on) == ([], ["bravo"])

