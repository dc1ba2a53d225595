"""Which vehicle the coordinator's separation watch asks to pause: the lower-priority one of a pair on one level,
on its way home too (its mission's last item under way: its API takes a pause there since ChangeMission does;
before, it refused, and two vehicles landing beside each other were not kept apart: seen on SITL, 3.4 m
horizontally and 0.5 m vertically); and the one to land after another (landings in turn)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

from executive.fleet.coordinator import Coordinator
from executive.fleet.vehicles import FLYING, VehicleTrack

HOME = (-30.0722, -51.1200)
def track(name: str, index: int, east_m: float, executives: Any, heading_home: bool) -> VehicleTrack:
    t = VehicleTrack(name, index, executives(name))
    t.status = FLYING
    t.state = {"telemetry": {"lat_deg": HOME[0], "lon_deg": HOME[1] + east_m / 96_000, "alt_msl_m": 50.0,
                             "armed": True, "on_ground": False},
               "progress": {"pois_total": 2, "reached": [1, 2] if heading_home else [1],
                            "next": None if heading_home else 2},
               "emergency": {"in_charge": None}}
    return t


def watched(tmp_path: Path, executives: Any, alpha_home: bool, bravo_home: bool) -> tuple[list[str], Coordinator]:
    fleet = SimpleNamespace(horizontal_m=15.0, layer_m=5.0)
    c = Coordinator(fleet, tmp_path)
    c.tracks = [track("alpha", 0, 0.0, executives, alpha_home), track("bravo", 1, 6.0, executives, bravo_home)]
    c._separation()
    c.close()  # waits for the pause asked
    return executives.asked, c


def test_the_lower_priority_vehicle_is_held_while_both_fly_their_pois(tmp_path: Path, executives) -> None:
    asked, c = watched(tmp_path, executives, alpha_home=False, bravo_home=False)
    assert asked == ["bravo"] and c.watch.held == {"bravo": "alpha"}


def test_one_on_its_way_home_is_held_when_it_is_the_lower_priority(tmp_path: Path, executives) -> None:
    asked, c = watched(tmp_path, executives, alpha_home=False, bravo_home=True)
    assert asked == ["bravo"] and c.watch.held == {"bravo": "alpha"}


def test_both_on_their_way_home_the_lower_priority_is_held(tmp_path: Path, executives) -> None:
    asked, c = watched(tmp_path, executives, alpha_home=True, bravo_home=True)
    assert asked == ["bravo"] and c.watch.held == {"bravo": "alpha"}
    assert c.watch.closest_level_home == {"vehicles": ["alpha", "bravo"], "horizontal_m": 6.0, "vertical_m": 0.0,
                                          "way_home": True}


def test_on_its_way_home_bravo_waits_on_its_layer_for_alpha_landing_beside_its_home(tmp_path: Path, executives) -> None:
    # Both on their way home, bravo 5 m above alpha's layer, 40 m from its home; alpha's home 8 m from bravo's:
    # alpha lands first, bravo is held (logged as a wait to land), and let go once alpha is down.
    c = Coordinator(SimpleNamespace(horizontal_m=15.0, layer_m=5.0), tmp_path)
    alpha, bravo = track("alpha", 0, -60.0, executives, True), track("bravo", 1, 40.0, executives, True)
    alpha.state["telemetry"]["alt_msl_m"] = 45.0  # type: ignore[index]
    c.homes = {"alpha": (HOME[0], HOME[1] - 8 / 96_000), "bravo": HOME}
    c.tracks = [alpha, bravo]
    c._separation()
    c.close()
    assert executives.asked == ["bravo"] and c.watch.held == {"bravo": "alpha"} and c.watch.landing == {"bravo"}
    (pause,) = [e for e in _events(tmp_path) if e["kind"] == "pause"]
    assert pause["why"] == "landing" and "holds on its layer to land after alpha" in pause["message"]
    alpha.state["telemetry"].update(armed=False, on_ground=True)  # type: ignore[index]
    _, release = c.watch.step([p for t in c.tracks for p in [_position(c, t)]], {"alpha", "bravo"},
                              {"alpha", "bravo"})
    assert release == ["bravo"]


def _position(c: Coordinator, t: VehicleTrack) -> Any:
    from dataclasses import replace

    from executive.fleet.positions import position_of
    p = position_of(t.name, t.index, t.telemetry())
    assert p is not None
    return replace(p, home=c.homes[t.name])


def _events(folder: Path) -> list[dict[str, Any]]:
    import json
    return [json.loads(line) for line in (folder / "coordinator.jsonl").read_text().splitlines() if line]


def test_one_whose_run_has_ended_is_in_nobody_s_way_whatever_its_last_state_said(tmp_path: Path, executives) -> None:
    # Seen on the mixed SITL fleet: alpha's last state read before its run ended still showed it in the air
    # (armed, not yet on the ground); bravo waited to land after it until its own battery ran low.
    c = Coordinator(SimpleNamespace(horizontal_m=15.0, layer_m=5.0), tmp_path)
    alpha, bravo = track("alpha", 0, -8.0, executives, True), track("bravo", 1, 40.0, executives, True)
    c.homes = {"alpha": (HOME[0], HOME[1] - 8 / 96_000), "bravo": HOME}
    c.tracks = [alpha, bravo]
    c.watch.held, c.watch.landing = {"bravo": "alpha"}, {"bravo"}
    bravo.status, alpha.status = "paused", "completed"
    c._separation()
    c.close()
    assert executives.asked == ["resume bravo"] and c.watch.held == {}


def test_letting_go_of_a_vehicle_an_operator_paused_too_says_it_is_still_paused(tmp_path: Path, executives) -> None:
    c = Coordinator(SimpleNamespace(horizontal_m=15.0, layer_m=5.0), tmp_path)
    c.tracks = [track("alpha", 0, 0.0, executives, False), track("bravo", 1, 6.0, executives, False)]
    c._separation()
    bravo = c.tracks[1]
    bravo.executive.api.held_by = ("operator",)  # type: ignore[union-attr]
    c._writes.submit(lambda: c._let_go("bravo"))
    c.close()
    asked = executives.asked
    assert asked == ["bravo", "resume bravo"] and "bravo" not in c.watch.held
    assert bravo.held_by == "operator"  # not "resumed": it hovers until the operator resumes it
    (resume,) = [e for e in _events(tmp_path) if e["kind"] == "resume"]
    assert resume["message"] == "bravo clear again: the fleet's hold ended, still paused by operator"
    assert resume["held_by"] == ["operator"]
