"""Take-offs in turn (executive.fleet.takeoffs): who is released at the release, who waits on the ground for whom,
when it goes, and that nobody waits for ever; and the coordinator's hook (its release and its ticks)."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from executive.fleet.coordinator import Coordinator
from executive.fleet.takeoffs import Pad, Seen, TakeOffs
from executive.fleet.vehicles import COMPLETED, FLYING, READY, VehicleTrack

HOME = (-30.0720, -51.1200)
H, LAYER = 15.0, 5.0


def at(east_m: float, north_m: float = 0.0) -> tuple[float, float]:
    return HOME[0] + north_m / 111_195.0, HOME[1] + east_m / (111_195.0 * math.cos(math.radians(HOME[0])))


def three(spacing_m: float = 3.0) -> TakeOffs:
    """alpha, bravo, charlie 3 m apart in a line, on layers 40, 45 and 50 m."""
    return TakeOffs([Pad(n, k, at(k * spacing_m), 40.0 + 5 * k) for k, n in enumerate(("alpha", "bravo", "charlie"))],
                    H, LAYER)


def up(where: tuple[float, float], alt: float) -> Seen:
    return Seen(where[0], where[1], alt, True)


class Said(list[tuple[str, str, dict[str, Any]]]):
    def __call__(self, kind: str, message: str, **fields: Any) -> None:
        self.append((kind, message, fields))


def test_homes_3_m_apart_the_highest_layer_goes_first_then_each_below_it_in_turn() -> None:
    q, said = three(), Said()
    assert q.start(["alpha", "bravo", "charlie"], 0.0, said) == ["charlie"]
    assert q.waiting == ["bravo", "alpha"]
    assert [(k, f["vehicle"], f["other"]) for k, _, f in said] == [("takeoff_wait", "bravo", "charlie"),
                                                                     ("takeoff_wait", "alpha", "charlie")]
    # charlie climbing over its home, then on its layer but still beside the others: nobody goes
    assert q.step({"charlie": up(at(6), 20.0)}, set(), 5.0, said) == []
    assert q.step({"charlie": up(at(10), 50.0)}, set(), 10.0, said) == []
    # charlie on its layer and away: bravo goes; alpha now waits for bravo (its climb beside it)
    assert q.step({"charlie": up(at(40), 50.0)}, set(), 12.0, said) == ["bravo"]
    assert q.waits_for == {"alpha": "bravo"}
    assert q.step({"charlie": up(at(80), 50.0), "bravo": up(at(3), 30.0)}, set(), 20.0, said) == []
    assert q.step({"charlie": up(at(90), 50.0), "bravo": up(at(40, 20), 45.0)}, set(), 25.0, said) == ["alpha"]
    kind, message, fields = said[-1]
    assert kind == "takeoff" and fields == {"vehicle": "alpha", "waited_for": ["charlie", "bravo"], "waited_s": 25.0,
                                         "clock": "wall"}
    assert "after 25.0 s waiting for charlie, bravo" in message
    assert q.waiting == []


def test_homes_apart_every_vehicle_is_released_at_once() -> None:
    q, said = three(spacing_m=40.0), Said()
    assert q.start(["alpha", "bravo", "charlie"], 0.0, said) == ["charlie", "bravo", "alpha"]
    assert said == []


def test_a_climb_passing_within_horizontal_m_of_a_far_home_holds_that_vehicle_until_past() -> None:
    q, said = three(spacing_m=40.0), Said()
    q.start(["charlie", "bravo"], 0.0, said)  # alpha is not released yet: it is the later one
    q.waiting = ["alpha"]
    # bravo climbs towards alpha's home, 5 m from it at 30 m: alpha waits
    assert q.step({"bravo": up(at(5), 30.0), "charlie": up(at(80), 50.0)}, set(), 3.0, said) == []
    assert q.waits_for == {"alpha": "bravo"}
    assert said[-1][1] == "alpha waits on the ground: bravo climbs within 15 m of alpha's home"
    assert q.step({"bravo": up(at(-30), 45.0), "charlie": up(at(80), 50.0)}, set(), 9.0, said) == ["alpha"]


def test_a_neighbour_on_the_ground_that_stays_there_holds_nobody() -> None:
    q, said = three(), Said()
    q.start(["alpha", "bravo", "charlie"], 0.0, said)
    # charlie's run ended on the ground (its preflight failed): bravo goes at once, then alpha waits for bravo
    assert q.step({}, {"charlie"}, 1.0, said) == ["bravo"]
    q.refused("bravo")  # bravo's start was not taken: it stays on the ground too
    assert q.step({}, {"charlie"}, 2.0, said) == ["alpha"]


def test_a_neighbour_that_does_not_take_off_within_the_limit_is_skipped_and_said() -> None:
    q, said = three(), Said()
    q.limit_s = 60.0
    q.start(["bravo", "charlie"], 0.0, said)
    assert q.step({"charlie": Seen(*at(6), 0.0, False)}, set(), 59.0, said) == []
    assert q.step({"charlie": Seen(*at(6), 0.0, False)}, set(), 61.0, said) == ["bravo"]
    assert [k for k, _, _ in said] == ["takeoff_wait", "takeoff_skip", "takeoff"]
    assert "bravo waits no longer for charlie: still in the way of its take-off 60 s on" in said[1][1]


def test_the_limit_runs_on_the_waiting_vehicles_own_autopilot_clock() -> None:
    # SITL at speed-up 10: 61 s of its autopilot's time are 6 s of the machine's; seen on three ArduCopter SITL,
    # bravo waited 90 s of the machine's (900 s of its own) for charlie, whose executive was killed as it climbed.
    q, said = three(), Said()
    q.limit_s = 60.0
    q.start(["bravo", "charlie"], 0.0, said)
    assert q.step({}, set(), 1.0, said, clocks={"bravo": 1000.0}) == []
    assert q.step({}, set(), 4.0, said, clocks={"bravo": 1030.0}) == []
    assert q.step({}, set(), 7.0, said, clocks={"bravo": 1061.0}) == ["bravo"]
    assert [k for k, _, _ in said][-2:] == ["takeoff_skip", "takeoff"]


def test_a_vehicle_waiting_itself_holds_the_lower_layer_beside_it() -> None:
    # delta (layer 60) waits for echo (layer 65) 3 m east of it; charlie (50) 3 m west of delta, far from echo:
    # charlie waits for delta, else delta would climb through charlie's layer beside it.
    pads = [Pad("charlie", 0, at(0), 50.0), Pad("delta", 1, at(3), 60.0), Pad("echo", 2, at(16), 65.0)]
    q, said = TakeOffs(pads, H, LAYER), Said()
    assert q.start(["charlie", "delta", "echo"], 0.0, said) == ["echo"]
    assert q.waits_for == {"delta": "echo", "charlie": "delta"}
    assert said[-1][1] == ("charlie waits on the ground: delta takes off first: its home 3.0 m from charlie's "
                           "and its layer, 60 m, higher")


# -- the coordinator's hook ---------------------------------------------------------------------------------
def test_one_landing_beside_its_home_holds_a_vehicle_on_the_ground_until_down() -> None:
    # charlie took off long ago and is back, coming down 4 m from alpha's home: alpha (released later) waits
    q, said = three(), Said()
    q.start(["charlie"], 0.0, said)
    q.waiting = ["alpha"]
    q.cleared.add(("charlie", "alpha"))  # it reached its layer and left long ago
    assert q.step({"charlie": up(at(4), 20.0)}, set(), 40.0, said) == []  # back, landing beside alpha
    assert said[-1][1] == ("alpha waits on the ground: charlie is 4.0 m from alpha's home at 20 m, under "
                           "alpha's layer and layer_m above it")
    assert q.step({"charlie": up(at(4), 44.0)}, set(), 41.0, said) == []  # under alpha's layer + layer_m
    assert q.step({"charlie": Seen(*at(6), 0.0, False)}, set(), 50.0, said) == ["alpha"]  # down


def test_a_neighbour_on_its_way_home_lands_first() -> None:
    q, said = three(), Said()
    q.start(["charlie"], 0.0, said)
    q.waiting = ["bravo"]
    q.cleared.add(("charlie", "bravo"))
    far = {"charlie": up(at(150), 50.0)}
    assert q.step(far, set(), 59.0, said, homeward={"charlie"}) == ["bravo"]  # far yet: bravo goes, ...
    q.waiting, q.released = ["bravo"], {"charlie": 0.0}
    assert q.step({"charlie": up(at(25), 50.0)}, set(), 60.0, said, homeward={"charlie"}) == []  # ... not now
    assert said[-1][1] == ("bravo waits on the ground: charlie comes home to land 3.0 m from bravo's home: it lands "
                           "first")
    assert q.step({"charlie": Seen(*at(6), 0.0, False)}, set(), 90.0, said, homeward={"charlie"}) == ["bravo"]
    q.waiting = ["alpha"]
    q.refused("bravo")
    assert q.step(far, set(), 100.0, said) == ["alpha"]  # not on its way home: far on its layer, no wait


class FakeExecutive:
    started = True

    def __init__(self, asked: list[str], name: str) -> None:
        self.asked, self.name = asked, name

    def release(self) -> bool:
        self.asked.append(self.name)
        return True

    def alive(self) -> bool:
        return True


def test_the_coordinator_releases_in_turn_and_says_who_waited_for_whom(tmp_path: Path) -> None:
    asked: list[str] = []
    vehicles = [SimpleNamespace(name=n, index=k, parameters={"altitude_m": 40.0 + 5 * k})
                for k, n in enumerate(("alpha", "bravo"))]
    fleet = SimpleNamespace(horizontal_m=H, layer_m=5.0, vehicles=vehicles)
    c = Coordinator(fleet, tmp_path)
    c.homes = {"alpha": at(0), "bravo": at(3)}
    c.plan = {"routes": {}}
    for k, n in enumerate(("alpha", "bravo")):
        t = VehicleTrack(n, k, FakeExecutive(asked, n))  # type: ignore[arg-type]
        t.status = READY
        c.tracks.append(t)
    c.save = lambda: None  # type: ignore[method-assign]
    c.release()
    assert asked == ["bravo"] and [t.status for t in c.tracks] == [READY, FLYING]
    bravo = c.tracks[1]
    bravo.state = {"telemetry": {"lat_deg": at(3)[0], "lon_deg": at(3)[1], "alt_rel_m": 20.0, "armed": True,
                                 "on_ground": False}}
    c._take_offs()
    assert asked == ["bravo"]
    bravo.state = {"telemetry": {"lat_deg": at(60)[0], "lon_deg": at(60)[1], "alt_rel_m": 45.0, "armed": True,
                                 "on_ground": False}}
    c._take_offs()
    c.close()  # waits for the release asked
    assert asked == ["bravo", "alpha"] and c.tracks[0].status == FLYING
    kinds = [(e["kind"], e.get("vehicle")) for e in c.log.events]
    assert kinds == [("takeoff_wait", "alpha"), ("release", None), ("takeoff", "alpha")]
    assert "alpha to take off in turn" in c.log.events[1]["message"]


def test_a_neighbour_whose_run_completed_holds_nobody_whatever_its_last_state_said(tmp_path: Path) -> None:
    # Its last state may have been read before it showed itself down (seen in a simulator flight: alpha waited
    # out the whole limit for charlie, landed and completed, its last telemetry still airborne over alpha's home).
    asked: list[str] = []
    vehicles = [SimpleNamespace(name=n, index=k, parameters={"altitude_m": 40.0 + 10 * k})
                for k, n in enumerate(("alpha", "charlie"))]
    c = Coordinator(SimpleNamespace(horizontal_m=H, layer_m=5.0, vehicles=vehicles), tmp_path)
    c.homes = {"alpha": at(0), "charlie": at(6)}
    for k, n in enumerate(("alpha", "charlie")):
        t = VehicleTrack(n, k, FakeExecutive(asked, n))  # type: ignore[arg-type]
        t.status = READY
        c.tracks.append(t)
    c.takeoffs = TakeOffs.of(c.fleet, c.homes)
    c.takeoffs.resume(["alpha"], ["charlie"], 0.0)
    charlie = c.tracks[1]
    charlie.state = {"telemetry": {"lat_deg": at(6)[0], "lon_deg": at(6)[1], "alt_rel_m": 3.0, "armed": True,
                                   "on_ground": False}}
    charlie.status = FLYING
    c._take_offs()
    assert c.takeoffs.waiting == ["alpha"]
    charlie.status = COMPLETED
    c._take_offs()
    c.close()
    assert asked == ["alpha"]
