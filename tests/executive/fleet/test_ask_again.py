"""A survivor that refuses a dropped vehicle's PoIs only for the moment (its mission not taking changes just then:
resynchronising after a link outage of its own) is asked again, a bounded number of times, on the fleet's clock;
one that refuses the PoIs themselves is not."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from executive.fleet.dropouts import ASK_AGAIN, ASK_AGAIN_AFTER_S, GROUND_ASKS, reallocate
from executive.fleet.vehicles import FLYING, VehicleTrack
from executive.mission.types import Poi

POIS = [Poi(-30.0720, -51.1200 + k * 0.001) for k in range(3)]
RESYNC = "the mission is not being flown now (LinkResync: waiting for the mission to read back)"
NO_FIX = ("no home or position yet to plan from (HOME_POSITION, GLOBAL_POSITION_INT): the mission is not being flown "
          "now; ask again once the autopilot has a position")


def survivor(executive: Any) -> VehicleTrack:
    t = VehicleTrack("bravo", 1, executive, numbers=[0])
    t.status = FLYING
    return t


def everything_to_the_first(starts: list[Any], pois: list[Poi], **_: Any) -> Any:
    return SimpleNamespace(routes={starts[0]: list(range(len(pois)))}, uncovered=[])


def flown(dropped: VehicleTrack, survivors: list[VehicleTrack], able: Any = None,
          on_ground: Any = None) -> tuple[Any, list[float]]:
    slept: list[float] = []
    r = reallocate(dropped, "battery_low", 0.0, survivors, lambda v: v.name, POIS, everything_to_the_first,
                   "makespan", 0.1, able=able, sleep=slept.append, on_ground=on_ground)
    return r, slept


def dropped_out() -> VehicleTrack:
    t = VehicleTrack("charlie", 2, None, numbers=[1, 2], assigned=[1, 2])
    t.status = "dropped_out"
    return t


def test_a_survivor_resynchronising_is_asked_again_and_takes_them(executives) -> None:
    bravo = survivor(executives("bravo", [RESYNC, RESYNC]))
    r, slept = flown(dropped_out(), [bravo])
    assert [(s.accepted, s.again) for s in r.sent] == [(False, 0), (False, 1), (True, 2)]
    assert slept == [ASK_AGAIN_AFTER_S] * 2 and r.uncovered == [] and bravo.assigned == [1, 2]


def test_asked_again_at_most_ask_again_times_then_uncovered_saying_so(executives) -> None:
    bravo = survivor(executives("bravo", [RESYNC] * 10))
    r, slept = flown(dropped_out(), [bravo])
    assert len(r.sent) == 1 + ASK_AGAIN and len(slept) == ASK_AGAIN
    assert [i for i, _ in r.uncovered] == [1, 2]
    assert all(f"asked again {ASK_AGAIN} times" in why for _, why in r.uncovered), r.uncovered


def test_a_refusal_of_the_pois_themselves_is_final(executives) -> None:
    why = "the rest of the flight needs about 92 % of the pack; 61 % is left less the reserve"
    bravo = survivor(executives("bravo", [why]))
    r, slept = flown(dropped_out(), [bravo])
    assert len(r.sent) == 1 and slept == [] and [i for i, _ in r.uncovered] == [1, 2]


def test_one_not_able_again_meanwhile_is_not_asked(executives) -> None:
    bravo = survivor(executives("bravo", [RESYNC]))
    r, slept = flown(dropped_out(), [bravo], able=lambda v: False)  # it reached its own last PoI meanwhile
    assert len(r.sent) == 1 and len(slept) == ASK_AGAIN and [i for i, _ in r.uncovered] == [1, 2]


def test_one_on_the_ground_without_a_position_yet_is_asked_again_until_it_has_one(executives) -> None:
    # Fleet campaign seed 7, mission 163: charlie's executive killed 29 s in, both survivors still waiting for
    # their autopilots' position (40 s); given up on after three asks, charlie's 7 PoIs went uncovered.
    bravo = survivor(executives("bravo", [NO_FIX] * 6))
    bravo.status = "ready"
    r, slept = flown(dropped_out(), [bravo], on_ground=lambda v: v.status == "ready")
    assert [s.accepted for s in r.sent] == [False] * 6 + [True] and len(slept) == 6
    assert r.uncovered == [] and bravo.assigned == [1, 2]
    # Never for ever: GROUND_ASKS at most; one in the air is asked ASK_AGAIN times, as before.
    bravo = survivor(executives("bravo", [NO_FIX] * (GROUND_ASKS + 5)))
    r, slept = flown(dropped_out(), [bravo], on_ground=lambda v: True)
    assert len(slept) == GROUND_ASKS and [i for i, _ in r.uncovered] == [1, 2]
    bravo = survivor(executives("bravo", [NO_FIX] * 10))
    r, slept = flown(dropped_out(), [bravo], on_ground=lambda v: False)
    assert len(slept) == ASK_AGAIN and [i for i, _ in r.uncovered] == [1, 2]


def test_pois_a_survivor_holds_already_are_not_planned_again(executives) -> None:
    # Fleet campaign seed 7, mission 288: charlie, silent, dropped out and bravo took its PoIs; heard again, charlie
    # flew them on (bravo, in a link outage of its own, could not skip them); then bravo dropped out with them left,
    # and the re-plan neither sent them nor reported them uncovered.
    charlie = survivor(executives("charlie", []))
    charlie.name, charlie.assigned, charlie.reached = "charlie", [1, 2], {1}
    r, slept = flown(dropped_out(), [charlie])
    assert r.kept == {"charlie": [1, 2]} and r.sent == [] and r.uncovered == [] and slept == []
    assert r.as_json()["kept"] == {"charlie": [1, 2]}


def test_a_survivor_whose_api_has_gone_quiet_is_not_sent_to_but_asked_again(executives) -> None:
    # Fleet campaign seed 7, mission 334: bravo's PoIs were sent to charlie 10 s into its API's silence, and the send
    # (and the re-plan queue behind it) waited out the client's 40 s.
    from executive.fleet.dropouts import QUIET_S
    from executive.schema.clock import monotonic
    bravo = survivor(executives("bravo", []))
    bravo.last_ok = monotonic() - QUIET_S - 5.0
    r, _ = flown(dropped_out(), [bravo])
    assert len(r.sent) == 1 + ASK_AGAIN and all(s.unreachable for s in r.sent) and bravo.executive.client().added == 0
    assert "has not answered for" in r.sent[0].reason and [i for i, _ in r.uncovered] == [1, 2]
    bravo.last_ok = monotonic()  # answering again: sent to, and it takes them
    r, _ = flown(dropped_out(), [bravo])
    assert [s.accepted for s in r.sent] == [True] and bravo.assigned == [1, 2]
