"""Landings in turn (executive.fleet.landings), on positions alone: who waits on its layer near its landing point,
for whom, and when it may come down."""

from __future__ import annotations

import math

from executive.fleet.landings import landing_waits
from executive.fleet.positions import Position
from executive.fleet.separation import SeparationWatch

HOME = (-30.0720, -51.1200)
H, LAYER = 15.0, 5.0


def at(east_m: float, north_m: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north_m / 111_195.0, HOME[1] + east_m / (111_195.0 * math.cos(math.radians(HOME[0])))


def vehicle(name: str, index: int, where: tuple[float, float], alt: float, home: tuple[float, float],
            airborne: bool = True) -> Position:
    return Position(name, index, where[0], where[1], alt, airborne, home)


def test_the_higher_waits_near_its_home_for_the_lower_landing_beside_it() -> None:
    alpha = vehicle("alpha", 0, at(-50), 40.0, at(-8))  # on its way home, its home 8 m from bravo's
    bravo = vehicle("bravo", 1, at(30), 45.0, at(0))
    assert landing_waits([alpha, bravo], {"alpha", "bravo"}, H, LAYER) == {"bravo": "alpha"}
    down = vehicle("alpha", 0, at(-8), 0.0, at(-8), airborne=False)
    assert landing_waits([down, bravo], {"alpha", "bravo"}, H, LAYER, {"bravo": "alpha"}) == {}


def test_on_one_level_the_one_earlier_in_the_file_lands_first() -> None:
    alpha = vehicle("alpha", 0, at(-30), 40.0, at(-8))
    bravo = vehicle("bravo", 1, at(30), 40.0, at(0))
    assert landing_waits([alpha, bravo], {"alpha", "bravo"}, H, LAYER) == {"bravo": "alpha"}


def test_homes_far_apart_nobody_waits() -> None:
    alpha = vehicle("alpha", 0, at(-250), 40.0, at(-200))
    bravo = vehicle("bravo", 1, at(30), 45.0, at(0))
    assert landing_waits([alpha, bravo], {"alpha", "bravo"}, H, LAYER) == {}


def test_a_way_home_crossing_its_landing_point_below_it_holds_it_until_past() -> None:
    # charlie, on its way home 150 m west of bravo's home to its own 150 m east, passes over bravo's at 30 m.
    bravo = vehicle("bravo", 1, at(0, 40), 45.0, at(0))
    charlie = vehicle("charlie", 2, at(-150), 30.0, at(150))
    assert landing_waits([bravo, charlie], {"bravo", "charlie"}, H, LAYER) == {"bravo": "charlie"}
    past = vehicle("charlie", 2, at(40), 30.0, at(150))
    assert landing_waits([bravo, past], {"bravo", "charlie"}, H, LAYER, {"bravo": "charlie"}) == {}
    above = vehicle("charlie", 2, at(-150), 50.0, at(150))  # crossing above it: bravo comes down away from it
    assert landing_waits([bravo, above], {"bravo", "charlie"}, H, LAYER) == {}
    elsewhere = vehicle("charlie", 2, at(-150, 200), 30.0, at(150, 200))
    assert landing_waits([bravo, elsewhere], {"bravo", "charlie"}, H, LAYER) == {}


def test_one_flying_its_pois_over_the_landing_point_below_it_holds_it() -> None:
    bravo = vehicle("bravo", 1, at(0, 40), 45.0, at(0))
    alpha = vehicle("alpha", 0, at(5, -5), 40.0, at(-8))  # not on its way home: only where it is counts
    assert landing_waits([alpha, bravo], {"bravo"}, H, LAYER) == {"bravo": "alpha"}
    away = vehicle("alpha", 0, at(5, -60), 40.0, at(-8))
    assert landing_waits([away, bravo], {"bravo"}, H, LAYER) == {}


def test_far_from_its_landing_point_it_flies_on_but_once_held_it_waits_wherever_it_is() -> None:
    alpha = vehicle("alpha", 0, at(-30), 40.0, at(-8))
    far = vehicle("bravo", 1, at(400), 45.0, at(0))
    assert landing_waits([alpha, far], {"alpha", "bravo"}, H, LAYER) == {}
    assert landing_waits([alpha, far], {"alpha", "bravo"}, H, LAYER, {"bravo": "alpha"}) == {"bravo": "alpha"}


def test_the_watch_holds_the_waiting_one_and_lets_it_go_once_the_other_is_down() -> None:
    watch = SeparationWatch(H, LAYER)
    alpha = vehicle("alpha", 0, at(-20), 40.0, at(-8))
    bravo = vehicle("bravo", 1, at(30), 45.0, at(0))
    hold, release = watch.step([alpha, bravo], {"alpha", "bravo"}, {"alpha", "bravo"})
    assert [(p.second.name, p.first.name, p.landing) for p in hold] == [("bravo", "alpha", True)] and not release
    watch.took(hold[0])
    assert watch.held == {"bravo": "alpha"} and watch.landing == {"bravo"} and watch.landing_waits == 1
    lower = vehicle("alpha", 0, at(-8), 20.0, at(-8))  # alpha coming down: bravo still waits
    assert watch.step([lower, bravo], {"alpha", "bravo"}, {"alpha", "bravo"}) == ([], [])
    down = vehicle("alpha", 0, at(-8), 0.0, at(-8), airborne=False)
    assert watch.step([down, bravo], {"alpha", "bravo"}, {"alpha", "bravo"}) == ([], ["bravo"])


def test_one_an_emergency_has_taken_is_never_held_but_the_others_wait_for_it() -> None:
    watch = SeparationWatch(H, LAYER)
    alpha = vehicle("alpha", 0, at(-20), 40.0, at(-8))  # battery_low's RTL: not to be held
    bravo = vehicle("bravo", 1, at(30), 45.0, at(0))
    hold, _ = watch.step([alpha, bravo], {"bravo"}, {"alpha", "bravo"})
    assert [(p.second.name, p.first.name) for p in hold] == [("bravo", "alpha")]
    ahead = vehicle("charlie", 2, at(60), 50.0, at(0, 8))  # charlie would wait for alpha: it is held
    hold, _ = SeparationWatch(H, LAYER).step([alpha, ahead], {"charlie"}, {"alpha", "charlie"})
    assert [(p.second.name, p.first.name) for p in hold] == [("charlie", "alpha")]
    higher = vehicle("alpha", 0, at(-20), 60.0, at(-8))  # alpha would wait for bravo: never asked
    hold, _ = SeparationWatch(H, LAYER).step([higher, bravo], {"bravo"}, {"alpha", "bravo"})
    assert hold == []


def test_the_closest_on_one_level_is_measured_apart_from_the_closest_at_all() -> None:
    watch = SeparationWatch(H, LAYER)
    watch.step([vehicle("alpha", 0, at(0), 40.0, at(0)), vehicle("bravo", 1, at(3), 60.0, at(3))], set(), set())
    watch.step([vehicle("alpha", 0, at(0), 40.0, at(0)), vehicle("bravo", 1, at(20), 42.0, at(3))], set(),
               {"bravo"})
    assert watch.min_at is not None and watch.min_at["horizontal_m"] == 3.0
    assert watch.closest_level == watch.closest_level_home == {"vehicles": ["alpha", "bravo"], "horizontal_m": 20.0,
                                                               "vertical_m": 2.0, "way_home": True}


def test_one_already_over_the_other_s_landing_point_lands_first_whatever_its_place_in_the_file() -> None:
    alpha = vehicle("alpha", 0, at(-120), 40.0, at(-4))  # coming home on bravo's level
    bravo = vehicle("bravo", 1, at(0), 40.0, at(4))  # over the field (a PoI between the homes), now going home
    assert landing_waits([alpha, bravo], {"alpha", "bravo"}, H, LAYER) == {"alpha": "bravo"}


def test_never_one_held_for_another_held_itself_and_a_hold_for_one_that_waits_to_land_ends() -> None:
    watch = SeparationWatch(H, LAYER)
    alpha = vehicle("alpha", 0, at(-120), 40.0, at(-4))
    bravo = vehicle("bravo", 1, at(0, 10), 38.0, at(4))  # flying its PoIs over alpha's landing point
    hold, _ = watch.step([alpha, bravo], {"alpha", "bravo"}, {"alpha"})
    assert [(p.second.name, p.landing) for p in hold] == [("alpha", True)]
    watch.took(hold[0])
    close = vehicle("alpha", 0, at(-8, 5), 40.0, at(-4))  # its hold taken late, on bravo's level beside it
    assert watch.step([close, bravo], {"alpha", "bravo"}, {"alpha"}) == ([], [])  # bravo is not held for it
    watch.held["bravo"] = "alpha"  # had it been (an earlier conflict): let go, so that it clears the way
    assert watch.step([close, bravo], {"alpha", "bravo"}, {"alpha"})[1] == ["bravo"]


def test_one_climbing_to_its_layer_is_held_to_land_once_there_not_on_the_levels_it_climbs_through() -> None:
    # Seed 7, mission 72: charlie's RTL climbed from the survey's 40 m to its 55 m layer; held to land after bravo
    # at 47.6 m, it hovered on bravo's 50 m layer, and bravo flew home past it at 5.7 m.
    watch = SeparationWatch(H, LAYER)
    bravo = vehicle("bravo", 0, at(-20), 50.0, at(-8))
    for t, alt in ((0.0, 46.5), (0.5, 47.75), (1.0, 49.0)):  # 2.5 m/s up, through bravo's level
        charlie = vehicle("charlie", 1, at(30), alt, at(0))
        hold, _ = watch.step([bravo, charlie], {"bravo", "charlie"}, {"bravo", "charlie"}, now=t)
        assert [p.second.name for p in hold] == ([] if t else ["charlie"]), (t, hold)  # not known climbing at 0
        watch.held.clear()
    level = vehicle("charlie", 1, at(30), 55.0, at(0))
    for t in (1.5, 2.0, 2.5):  # on its layer: its climb over
        hold, _ = watch.step([bravo, level], {"bravo", "charlie"}, {"bravo", "charlie"}, now=t)
    assert [(p.second.name, p.first.name, p.landing) for p in hold] == [("charlie", "bravo", True)]


def test_one_that_would_wait_in_the_others_way_home_on_its_level_is_not_held_there() -> None:
    # Seed 7, mission 72: charlie, 1.5 m short of its 55 m layer, held to land after bravo on bravo's level (50 m)
    # where bravo's way home ran past it: bravo flew by at 5.8 m. It goes on; on its layer it is held.
    bravo = vehicle("bravo", 0, at(-200), 50.0, at(-8))
    charlie = vehicle("charlie", 1, at(-100, 5), 53.5, at(0))
    ways = {"bravo": at(-8), "charlie": at(0)}
    hold, _ = SeparationWatch(H, LAYER).step([bravo, charlie], {"bravo", "charlie"}, {"bravo", "charlie"}, ways=ways)
    assert not any(p.landing for p in hold), hold
    level = vehicle("charlie", 1, at(-100, 5), 55.0, at(0))  # above bravo's level: waits there
    hold, _ = SeparationWatch(H, LAYER).step([bravo, level], {"bravo", "charlie"}, {"bravo", "charlie"}, ways=ways)
    assert [(p.second.name, p.first.name, p.landing) for p in hold] == [("charlie", "bravo", True)]
    aside = vehicle("charlie", 1, at(-100, 60), 53.5, at(0, 5))  # bravo's way home nowhere near it: held
    ways_aside = {"bravo": at(-8), "charlie": at(0, 5)}
    hold, _ = SeparationWatch(H, LAYER).step([bravo, aside], {"bravo", "charlie"}, {"bravo", "charlie"},
                                             ways=ways_aside)
    assert [(p.second.name, p.landing) for p in hold] == [("charlie", True)], hold
