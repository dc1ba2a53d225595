"""A vehicle dropped out by its own emergency while its autopilot still flies the mission's mode (the failsafe's
DO_SET_MODE not yet taken) may reach the waypoint ahead meanwhile: its re-plan waits for its state to show the
failsafe's mode, and a PoI reached in that time is not handed to a survivor (seen in a CI run of
tests/test_fleet_flights.py: PoI 23 flown by charlie, at its battery_low, and by bravo)."""

from __future__ import annotations

import threading
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.fleet import coordinator as coordinator_module
from executive.fleet.coordinator import Coordinator
from executive.fleet.dropouts import Reallocation, Sent
from executive.fleet.vehicles import FLYING, VehicleTrack
from executive.schema.clock import monotonic


def _state(mode: str, reached: list[int], autopilot: int = mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA) -> dict:
    return {"telemetry": {"armed": True, "mode": mode, "mav_autopilot": autopilot,
                          "vehicle_type": mavlink2.MAV_TYPE_QUADROTOR},
            "emergency": {"in_charge": "battery_low", "fired": ["battery_low"]},
            "progress": {"reached": reached}}


def _replanned(tmp_path, monkeypatch, track: VehicleTrack, later: dict | None, after_s: float) -> list[int]:
    """What the re-plan of ``track``'s drop-out took as left, its state becoming ``later`` ``after_s`` on."""
    left: list[list[int]] = []
    done = threading.Event()

    def reallocate(dropped, reason, event, *args, **kwargs):
        left.append(list(dropped.left()))
        done.set()
        return Reallocation(dropped.name, reason, left[-1], routes={"bravo": left[-1]},
                            sent=[Sent("bravo", left[-1], accepted=True)], accepted_s=monotonic() - event)

    monkeypatch.setattr(coordinator_module, "reallocate", reallocate)
    fleet = SimpleNamespace(horizontal_m=15.0, layer_m=5.0, vehicles=[], objective="makespan", time_limit_s=1.0,
                            work=SimpleNamespace(survey=None), lost_after_s=10.0)
    coordinator = Coordinator(fleet, tmp_path)
    coordinator._survivors = lambda dropped: []
    coordinator.save = lambda: None
    coordinator.tracks = [track]

    def becomes() -> None:
        threading.Event().wait(after_s)
        with track._lock:
            track.state, track.last_ok = later, monotonic()

    changer = threading.Thread(target=becomes, daemon=True)
    if later is not None:
        changer.start()
    try:
        track.result = {"result": "aborted"}  # not silent: no reckoning of a route flown on
        coordinator._dropout(track, "emergency battery_low in charge", monotonic())
        assert done.wait(10)
    finally:
        coordinator.close()
    return left[0]


def _charlie(state: dict) -> VehicleTrack:
    return VehicleTrack("charlie", 2, None, numbers=[20, 21, 22, 23], assigned=[20, 21, 22, 23], reached={20, 21},
                        status=FLYING, state=state, last_ok=monotonic())


def test_a_poi_reached_before_the_failsafes_mode_is_taken_is_not_replanned(tmp_path, monkeypatch):
    charlie = _charlie(_state("AUTO", [1, 2]))
    # Its next waypoint reached 0.3 s on, and RTL taken with it.
    left = _replanned(tmp_path, monkeypatch, charlie, _state("RTL", [1, 2, 3]), 0.3)
    assert left == [23]


@pytest.mark.parametrize("autopilot, mission_mode", [(mavlink2.MAV_AUTOPILOT_PX4, "MISSION")])
def test_px4s_mission_mode_is_waited_out_as_arducopters_auto(tmp_path, monkeypatch, autopilot, mission_mode):
    charlie = _charlie(_state(mission_mode, [1, 2], autopilot))
    left = _replanned(tmp_path, monkeypatch, charlie, _state("RTL", [1, 2, 3], autopilot), 0.3)
    assert left == [23]


def test_a_vehicle_already_in_its_failsafes_mode_is_replanned_at_once(tmp_path, monkeypatch):
    charlie = _charlie(_state("RTL", [1, 2]))
    # Were it waited for, the reach 0.5 s on would be taken off its PoIs left.
    left = _replanned(tmp_path, monkeypatch, charlie, _state("RTL", [1, 2, 3]), 0.5)
    assert left == [22, 23]


def test_a_mode_never_taken_is_waited_for_no_longer_than_the_settle(tmp_path, monkeypatch):
    monkeypatch.setattr(coordinator_module, "SETTLE_S", 0.3)
    charlie = _charlie(_state("AUTO", [1, 2]))
    left = _replanned(tmp_path, monkeypatch, charlie, _state("AUTO", [1, 2, 3]), 3.0)
    assert left == [22, 23]


def test_a_state_not_answered_afresh_is_not_waited_for(tmp_path, monkeypatch):
    # Its API silent (or its executive killed) with its last state in AUTO under an emergency: that state will not
    # change, and waiting for it would only take from the re-plan's time.
    charlie = _charlie(_state("AUTO", [1, 2]))
    charlie.last_ok = monotonic() - 5.0
    left = _replanned(tmp_path, monkeypatch, charlie, None, 0.0)
    assert left == [22, 23]
