"""The coordinator's leases (executive.fleet.leases): each hold renewed while needed, taken over on --attach."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from executive.api.client import Answer
from executive.fleet import leases
from executive.fleet.takeoffs import Pad, TakeOffs


class _Client:
    def __init__(self, calls: list[tuple[Any, ...]], name: str) -> None:
        self.calls, self.name = calls, name

    def pause(self, wait_s: float | None = None, for_s: float | None = None, holder: str | None = None) -> Answer:
        self.calls.append(("pause", self.name, for_s))
        return Answer(200, "accepted", "BRAKE already", {})

    def set_input(self, name: str, value: Any, wait_s: float | None = None) -> Answer:
        self.calls.append(("set_input", self.name, name, value))
        return Answer(200, "accepted", "", {})


def _coordinator(held: dict[str, str], waiting: list[str]) -> Any:
    calls: list[tuple[Any, ...]] = []
    said: list[tuple[str, str]] = []
    tracks = {n: SimpleNamespace(name=n, state=None, executive=SimpleNamespace(
        started=True, client=lambda n=n: _Client(calls, n))) for n in ("alpha", "bravo", "charlie")}
    takeoffs = TakeOffs([Pad(n, k, (0.0, 0.001 * k), 40.0) for k, n in enumerate(tracks)], 15.0, 5.0)
    takeoffs.waiting = list(waiting)
    c = SimpleNamespace(watch=SimpleNamespace(held=dict(held)), _pending=set(), _track=tracks.__getitem__,
                        _submit=lambda job: job(), takeoffs=takeoffs, leases=leases.Leases(),
                        log=SimpleNamespace(write=lambda kind, message, **_: said.append((kind, message))))
    return c, calls, said, tracks


def test_each_hold_is_renewed_every_renew_s_while_needed_and_forgotten_after():
    c, calls, said, _ = _coordinator({"bravo": "alpha"}, ["charlie"])
    c.leases.placed(leases.PAUSE, "bravo", 0.0)  # its pause, just taken
    leases.renew(c, 0.5)
    assert calls == [("set_input", "charlie", leases.HOLD_INPUT, calls[0][3])] and calls[0][3] > 0
    leases.renew(c, 1.9)
    assert len(calls) == 1  # none due yet
    leases.renew(c, 2.0)
    assert ("pause", "bravo", leases.PAUSE_LEASE_S) in calls and len(calls) == 2
    leases.renew(c, 2.6)
    assert calls[-1][:3] == ("set_input", "charlie", leases.HOLD_INPUT) and len(calls) == 3
    assert calls[-1][3] > calls[0][3]  # a new number: the renewal
    c.watch.held.clear()  # clear again: let go, its pause no longer renewed
    c.takeoffs.waiting.clear()
    before = len(calls)
    for now in (5.0, 10.0, 20.0):
        leases.renew(c, now)
    assert len(calls) == before and not said


def test_a_coordinator_attached_renews_the_holds_it_finds_at_once_and_says_so():
    c, calls, said, _ = _coordinator({"bravo": "alpha"}, ["charlie"])
    c.leases.inherited = {(leases.PAUSE, "bravo"), (leases.TURN, "charlie")}
    leases.renew(c, 100.0)  # its first tick
    assert {call[:2] for call in calls} == {("pause", "bravo"), ("set_input", "charlie")}
    assert [k for k, _ in said] == ["lease", "lease"]
    assert "bravo: its pause (giving way to alpha) taken over" in said[0][1] + said[1][1]


def test_one_that_took_off_by_itself_its_hold_lapsed_counts_as_released():
    c, calls, said, tracks = _coordinator({}, ["bravo", "charlie"])
    tracks["bravo"].state = {"tree": [{"class": "WaitForStart", "status": "SUCCESS"}]}
    tracks["charlie"].state = {"tree": [{"class": "WaitForStart", "status": "RUNNING"}]}
    leases.renew(c, 50.0)
    assert c.takeoffs.waiting == ["charlie"] and c.takeoffs.released["bravo"] == 50.0
    assert said == [("takeoff", "bravo took off by itself: its hold to take off in turn lapsed")]
    assert [call[1] for call in calls] == ["charlie"]


def test_a_pause_just_asked_is_renewed_renew_s_after_not_as_soon_as_its_request_is_done():
    c, calls, _, _ = _coordinator({"bravo": "alpha"}, [])
    c._pending.add("bravo")  # the watch's pause of it under way (and its half second after)
    c.leases.placed(leases.PAUSE, "bravo", 0.0)
    leases.renew(c, 0.2)
    c._pending.discard("bravo")
    leases.renew(c, 0.7)
    assert calls == []  # (renewed at 0.7 s, its record lost while the pause was under way)
    leases.renew(c, 2.0)
    assert calls == [("pause", "bravo", leases.PAUSE_LEASE_S)]


def test_an_api_vehicle_waiting_its_turn_gets_the_hold_where_its_tree_declares_it():
    c, calls, _, tracks = _coordinator({}, ["bravo", "charlie"])
    for name in ("bravo", "charlie"):
        tracks[name].executive.started = False  # api: vehicles, released through their own gated trees
    tracks["bravo"].state = {"inputs": {leases.HOLD_INPUT: {"type": "int", "value": 0}}}
    tracks["charlie"].state = {"inputs": {"fleet_start": {"type": "bool", "value": False}}}
    leases.renew(c, 1.0)
    assert [call[:3] for call in calls] == [("set_input", "bravo", leases.HOLD_INPUT)]
    assert leases.takes_hold(tracks["bravo"]) and not leases.takes_hold(tracks["charlie"])


def test_an_executive_from_before_pause_holders_is_paused_without_one_and_the_log_says_so():
    from executive.api.client import ApiError

    class _Old(_Client):
        def pause(self, wait_s: float | None = None, for_s: float | None = None, holder: str | None = None) -> Answer:
            if holder is not None:  # its API refused any field it did not know (a 400 naming it)
                raise ApiError("POST pause: 400 holder: unknown field", 400, {"field": "holder"})
            return super().pause(wait_s, for_s)

    c, calls, said, tracks = _coordinator({"bravo": "alpha"}, [])
    tracks["bravo"].executive.client = lambda: _Old(calls, "bravo")
    c.holderless = set()
    for now in (0.0, 2.0):
        leases.renew(c, now)
    assert calls == [("pause", "bravo", leases.PAUSE_LEASE_S)] * 2
    assert [k for k, _ in said] == ["note"] and "takes no pause holder" in said[0][1]
