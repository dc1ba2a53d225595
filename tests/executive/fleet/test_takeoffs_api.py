"""Take-offs in turn, the loose ends: the limit is the fleet file's ``separation.takeoff_limit_s`` (checked at its
line), ``waited_s`` is counted on the clock the limit runs on (the waiting vehicle's autopilot's), and api: vehicles
take part where the coordinator can: one whose own tree waits on ``fleet_start`` is released in turn, one taking off
on its own holds a neighbour beside its climb."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

from behaviours import leaf_registry
from executive.fleet.coordinator import Coordinator
from executive.fleet.file import load_fleet
from executive.fleet.takeoffs import TakeOffs
from executive.fleet.turns import gated
from executive.fleet.vehicles import FLYING, READY, VehicleTrack
from tests.executive.fleet.test_fleet_file import VEHICLES, fleet_file, problems
from tests.executive.fleet.test_takeoffs import Said, at, three, up


def test_the_limit_is_a_fleet_file_key_checked_at_its_line(tmp_path: Path) -> None:
    fleet = load_fleet(fleet_file(tmp_path, extra="separation: {takeoff_limit_s: 45}\n"), leaf_registry())
    assert fleet.takeoff_limit_s == 45.0
    assert TakeOffs.of(fleet, {"alpha": at(0), "bravo": at(3)}).limit_s == 45.0
    assert load_fleet(fleet_file(tmp_path), leaf_registry()).takeoff_limit_s == 180.0
    errors = problems(fleet_file(tmp_path, VEHICLES, "separation: {takeoff_limit_s: 0}\n"))
    assert any("fleet.yaml:15" in e and "takeoff_limit_s" in e for e in errors), errors
    errors = problems(fleet_file(tmp_path, VEHICLES, "separation: {takeoff_limit: 60}\n"))
    assert any("fleet.yaml:15" in e and "takeoff_limit_s" in e for e in errors), errors


def test_waited_s_is_counted_on_the_waiting_vehicles_autopilot_clock() -> None:
    q, said = three(), Said()  # SITL at speed-up 10: 4 s of the fleet's clock, 40 s of bravo's
    q.start(["bravo", "charlie"], 0.0, said)
    assert q.step({"charlie": up(at(6), 10.0)}, set(), 1.0, said, clocks={"bravo": 500.0}) == []
    assert q.step({"charlie": up(at(60), 50.0)}, set(), 5.0, said, clocks={"bravo": 540.0}) == ["bravo"]
    takeoff = [f for k, _, f in said if k == "takeoff"]
    assert [(f["waited_s"], f["clock"]) for f in takeoff] == [(40.0, "autopilot")]
    q, said = three(), Said()  # no clock heard: the fleet's
    q.start(["bravo", "charlie"], 0.0, said)
    q.step({"charlie": up(at(60), 50.0)}, set(), 5.0, said)
    assert [(f["waited_s"], f["clock"]) for k, _, f in said if k == "takeoff"] == [(5.0, "wall")]


class ApiExecutive:
    """An executive on the vehicle's own Pi (api:): the coordinator did not start it."""

    started = False

    def __init__(self, asked: list[str], name: str) -> None:
        self.asked, self.name = asked, name

    def release(self) -> bool:
        self.asked.append(self.name)
        return True

    def alive(self) -> bool | None:
        return None


class OurExecutive(ApiExecutive):
    started = True


def _coordinator(tmp_path: Path, asked: list[str], alpha_gated: bool) -> Coordinator:
    vehicles = [SimpleNamespace(name=n, index=k, parameters={"altitude_m": 40.0 + 5 * k})
                for k, n in enumerate(("alpha", "bravo"))]
    c = Coordinator(SimpleNamespace(horizontal_m=15.0, layer_m=5.0, vehicles=vehicles), tmp_path)
    c.homes, c.plan = {"alpha": at(0), "bravo": at(3)}, {"routes": {}}
    c.save = lambda: None  # type: ignore[method-assign]
    alpha = VehicleTrack("alpha", 0, ApiExecutive(asked, "alpha"))  # type: ignore[arg-type]
    alpha.state = {"telemetry": {"lat_deg": at(0)[0], "lon_deg": at(0)[1], "alt_rel_m": 0.0, "armed": False,
                                 "on_ground": True},
                   "inputs": {"fleet_start": {"value": False, "type": "bool"}} if alpha_gated else {}}
    bravo = VehicleTrack("bravo", 1, OurExecutive(asked, "bravo"))  # type: ignore[arg-type]
    for t in (alpha, bravo):
        t.status = READY
        c.tracks.append(t)
    return c


def _climbs(t: VehicleTrack, where: tuple[float, float], alt: float) -> None:
    t.state = {"telemetry": {"lat_deg": where[0], "lon_deg": where[1], "alt_rel_m": alt, "armed": True,
                             "on_ground": False}}


def test_an_api_vehicle_whose_tree_waits_on_fleet_start_is_released_in_turn(tmp_path: Path) -> None:
    asked: list[str] = []
    c = _coordinator(tmp_path, asked, alpha_gated=True)
    assert gated(c.tracks[0]) and not gated(c.tracks[1])
    c.release()
    assert asked == ["bravo"] and c.tracks[0].status == READY and c.takeoffs is not None
    assert c.takeoffs.waiting == ["alpha"]
    release = next(e for e in c.log.events if e["kind"] == "release")
    assert release["unleased"] == ["alpha"]  # its tree declares no fleet_hold: said, at the release
    assert "alpha: its tree declares no input fleet_hold, so if this coordinator dies" in release["message"]
    _climbs(c.tracks[1], at(3), 20.0)
    c._take_offs()
    assert asked == ["bravo"]
    _climbs(c.tracks[1], at(60), 45.0)
    c._take_offs()
    c.close()
    assert asked == ["bravo", "alpha"] and c.tracks[0].status == FLYING
    assert [(e["kind"], e.get("vehicle")) for e in c.log.events] == \
        [("takeoff_wait", "alpha"), ("release", None), ("takeoff", "alpha")]


def test_an_api_vehicle_taking_off_on_its_own_holds_its_neighbour_beside_its_climb(tmp_path: Path) -> None:
    asked: list[str] = []
    c = _coordinator(tmp_path, asked, alpha_gated=False)
    vehicles = c.fleet.vehicles
    c.fleet.vehicles = [SimpleNamespace(**{**vars(v), "parameters": {"altitude_m": 50.0 - 5 * v.index}})
                        for v in vehicles]  # alpha (api) now the higher layer: bravo, ours, waits for it
    c.tracks[0].state["telemetry"].update(armed=True)  # type: ignore[index]  # alpha arming on its own
    c.release()
    assert c.tracks[0].status == FLYING  # (not ours to release: its PoIs come once its mission flies)
    said: list[Any] = []
    c._take_offs()
    _climbs(c.tracks[0], at(0), 10.0)
    c._take_offs()
    assert asked == [] and c.takeoffs is not None and c.takeoffs.waiting == ["bravo"]
    _climbs(c.tracks[0], at(80), 50.0)
    c._take_offs()
    c.close()
    assert asked == ["bravo"] and not said
    waits = [e for e in c.log.events if e["kind"] == "takeoff_wait"]
    assert [(e["vehicle"], e["other"]) for e in waits] == [("bravo", "alpha")]


def test_the_limit_counts_each_hold_afresh_a_neighbour_out_of_the_way_between() -> None:
    # Seen under load: alpha waited for charlie's climb, then for bravo's; charlie, its hold at its PoI over, came
    # home to land beside alpha 200 s (alpha's clock) after its first hold began: skipped at once, as if it had
    # been in the way all along.
    q, said = three(), Said()
    q.limit_s = 100.0
    q.start(["alpha", "bravo", "charlie"], 0.0, said)
    clocks = {"alpha": 1000.0}
    q.step({}, set(), 1.0, said, clocks=clocks)  # charlie climbs: alpha and bravo wait
    q.step({"charlie": up(at(80), 50.0)}, set(), 2.0, said, clocks={"alpha": 1010.0})  # bravo goes; alpha waits on
    climbing = {"charlie": up(at(80), 50.0), "bravo": up(at(3), 20.0)}
    assert q.step(climbing, set(), 3.0, said, clocks={"alpha": 1050.0}) == []
    assert q.waits_for == {"alpha": "bravo"}
    coming = {"charlie": up(at(20), 30.0), "bravo": up(at(80, 30), 45.0)}  # charlie about to land beside alpha
    assert q.step(coming, set(), 4.0, said, {"charlie"}, clocks={"alpha": 1200.0}) == []
    assert q.waits_for == {"alpha": "charlie"}
    assert not [k for k, _, _ in said if k == "takeoff_skip"]
    assert q.step(coming, set(), 5.0, said, {"charlie"}, clocks={"alpha": 1301.0}) == ["alpha"]  # this hold's limit
    assert [k for k, _, _ in said if k == "takeoff_skip"] == ["takeoff_skip"]
