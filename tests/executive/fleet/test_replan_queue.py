"""The coordinator's re-plan queue: drop-outs seen while a re-plan runs are planned together in the next one (one
solve for all of them), each still logged as its own re-allocation with its own PoIs and time."""

from __future__ import annotations

import json
import threading
from types import SimpleNamespace

from executive.fleet import coordinator as coordinator_module
from executive.fleet.coordinator import Coordinator
from executive.fleet.dropouts import Reallocation, Sent
from executive.fleet.vehicles import VehicleTrack
from executive.schema.clock import monotonic


def _wait(condition, timeout_s: float = 10.0) -> None:
    end = monotonic() + timeout_s
    while not condition() and monotonic() < end:
        threading.Event().wait(0.01)
    assert condition()


def _coordinator(tmp_path, names):
    """A coordinator with no vehicles to plan over, its re-plan queue real, and ``names``' tracks (2 PoIs each)."""
    fleet = SimpleNamespace(horizontal_m=15.0, layer_m=5.0, vehicles=[], objective="makespan", time_limit_s=1.0,
                            work=SimpleNamespace(survey=None), lost_after_s=10.0)
    coordinator = Coordinator(fleet, tmp_path)
    coordinator._survivors = lambda dropped: []
    # No vehicles in this fleet to reckon a silent drop-out's route from (executive.fleet.silent): none flies on.
    coordinator._vehicle = lambda name: SimpleNamespace(route_parameters=lambda: None)
    coordinator.silent.reckoning = lambda *args: None
    coordinator.save = lambda: None
    coordinator.tracks = [VehicleTrack(name, k, None, assigned=[2 * k, 2 * k + 1]) for k, name in enumerate(names)]
    return coordinator, coordinator.tracks


def test_dropouts_seen_while_a_replan_runs_are_planned_together_in_the_next(tmp_path, monkeypatch):
    calls: list[tuple[str, list[int]]] = []
    gate = threading.Event()

    def reallocate(dropped, reason, event, survivors, starts, pois, *args, **kwargs):
        calls.append((dropped.name, list(dropped.left())))
        if len(calls) == 1:
            gate.wait(10)  # the first re-plan still running while two more vehicles drop out
        left = list(dropped.left())
        return Reallocation(dropped.name, reason, left, routes={"delta": left},
                            sent=[Sent("delta", left, accepted=True)], accepted_s=monotonic() - event)

    monkeypatch.setattr(coordinator_module, "reallocate", reallocate)
    coordinator, (alpha, bravo, charlie) = _coordinator(tmp_path, ("alpha", "bravo", "charlie"))
    try:
        coordinator._dropout(alpha, "battery", monotonic())
        _wait(lambda: len(calls) == 1)
        coordinator._dropout(bravo, "link", monotonic())
        coordinator._dropout(charlie, "pilot", monotonic())
        gate.set()
        _wait(lambda: coordinator._replanning == 0)
    finally:
        coordinator.close()
    assert calls == [("alpha", [0, 1]), ("bravo and charlie", [2, 3, 4, 5])]
    logged = [json.loads(line) for line in (tmp_path / "coordinator.jsonl").read_text().splitlines()]
    replans = {e["dropped"]: e for e in logged if e["kind"] == "reallocation"}
    assert set(replans) == {"alpha", "bravo", "charlie"}
    assert replans["bravo"]["left"] == [2, 3] and replans["charlie"]["left"] == [4, 5]
    assert replans["bravo"]["reason"] == "link" and replans["charlie"]["routes"] == {"delta": [4, 5]}
    assert [s["pois"] for s in replans["charlie"]["sent"]] == [[4, 5]]
    assert [r.dropped for r in coordinator.reallocations] == ["alpha", "bravo", "charlie"]


def test_a_dropout_queued_while_a_replan_waits_to_ask_again_counts_that_wait_as_waited(tmp_path, monkeypatch):
    # Fleet campaign seed 7, mission 232: bravo dropped out while charlie's re-plan waited for the survivors'
    # positions (asking again every 2 s); bravo's re-plan, queued behind it, was held to 11.8 s of it.
    calls: list[str] = []

    def reallocate(dropped, reason, event, survivors, starts, pois, *args, sleep, **kwargs):
        calls.append(dropped.name)
        if len(calls) == 1:
            sleep(0.5)  # asking a survivor again
        left = list(dropped.left())
        return Reallocation(dropped.name, reason, left, accepted_s=monotonic() - event)

    monkeypatch.setattr(coordinator_module, "reallocate", reallocate)
    coordinator, (alpha, bravo) = _coordinator(tmp_path, ("alpha", "bravo"))
    try:
        coordinator._dropout(alpha, "battery", monotonic())
        _wait(lambda: len(calls) == 1)
        coordinator._dropout(bravo, "link", monotonic())
        _wait(lambda: coordinator._replanning == 0)
    finally:
        coordinator.close()
    waited = {r.dropped: r.waited_s for r in coordinator.reallocations}
    assert waited["alpha"] == 0.0 and 0.3 < waited["bravo"] < 0.6, waited  # its share of the 0.5 s wait
