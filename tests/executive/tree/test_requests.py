"""Requests from outside the tree (executive.tree.requests) and a tree's declared inputs (loader.inputs)."""

from __future__ import annotations

import threading

import py_trees
import pytest

from executive.flight.mission_file import load_any
from executive.schema.ports import Port
from executive.schema.yaml_source import Problems
from executive.tree import blackboard
from executive.tree.registry import LeafRole
from executive.tree.requests import RequestDesk, RequestInbox, RequestKind, Verdict
from tests.conftest import ROOT

TARGET = Port("target_seen", bool, False, "the detector saw it")
CONFIDENCE = Port("confidence", float, 0.0, "", None, 0.0, 1.0)


def _registry():
    from executive.cli.inputs import leaves
    return leaves()


def test_a_tree_declares_its_inputs_with_type_range_and_default(tmp_path):
    (tmp_path / "t.yaml").write_text(
        "inputs:\n"
        "  target_seen: {type: bool, doc: the detector saw the target}\n"
        "  confidence: {type: float, minimum: 0, maximum: 1, default: 0.5}\n"
        "  camera: {type: str, choices: [nadir, oblique]}\n"
        f"root:\n  subtree: {ROOT / 'trees' / 'emergency.yaml'}\n")
    tree = load_any(tmp_path / "t.yaml", _registry())
    assert tree.inputs["target_seen"] == Port("target_seen", bool, False, "the detector saw the target")
    assert tree.inputs["confidence"].default == 0.5 and tree.inputs["confidence"].maximum == 1.0
    assert tree.inputs["camera"].default == "nadir"


@pytest.mark.parametrize("entry, said", [
    ("{type: vector}", "type must be one of bool, int, float, str, not 'vector'"),
    ("{type: float, minimum: 0, maximum: 1, default: 3}", "default or choice: x must be a number from 0 to 1"),
    ("{type: bool, minimum: 0}", "minimum must be a number, for an int or float"),
    ("{default: 1}", "needs key 'type'"),
    ("{type: int, colour: red}", "colour"),
])
def test_a_bad_input_declaration_is_an_error_at_its_line(tmp_path, entry, said):
    (tmp_path / "t.yaml").write_text(f"inputs:\n  x: {entry}\nroot:\n  subtree: {ROOT / 'trees' / 'emergency.yaml'}\n")
    with pytest.raises(Problems) as exc:
        load_any(tmp_path / "t.yaml", _registry())
    assert "t.yaml:2:" in str(exc.value) and said in str(exc.value), str(exc.value)


class _Taker(py_trees.behaviour.Behaviour):
    roles = (LeafRole.CHANGES,)
    ports = ()

    def update(self):
        return py_trees.common.Status.RUNNING


def _desk(root=None, inputs=(TARGET, CONFIDENCE)):
    blackboard.reset()
    inbox = RequestInbox()
    root = root or py_trees.composites.Sequence("s", memory=True, children=[_Taker("ChangeMission")])
    desk = RequestDesk(inbox, root, {p.name: p for p in inputs}, blackboard.write, blackboard.read)
    desk.prepare()
    return inbox, desk, root


def test_an_input_is_checked_against_its_declaration_and_written_before_the_tick():
    inbox, desk, _ = _desk()
    assert blackboard.read("target_seen") is False and blackboard.read("requests") == ()
    ok = inbox.submit(RequestKind.SET_INPUT, "test", name="target_seen", value=True)
    bad = inbox.submit(RequestKind.SET_INPUT, "test", name="confidence", value=1.5)
    unknown = inbox.submit(RequestKind.SET_INPUT, "test", name="altitude", value=3)
    desk.before_tick()
    assert ok.verdict is Verdict.ACCEPTED and blackboard.read("target_seen") is True
    assert bad.verdict is Verdict.REFUSED and bad.reason == "confidence must be a number from 0 to 1, not 1.5"
    assert blackboard.read("confidence") == 0.0  # a refused request changes nothing
    assert unknown.reason == "the tree declares no input 'altitude' (its inputs: confidence, target_seen)"


def test_a_change_goes_to_the_tree_while_its_taker_runs_and_is_refused_when_none_does():
    inbox, desk, root = _desk()
    root.tick_once()
    pause = inbox.submit(RequestKind.PAUSE, "test")
    desk.before_tick()
    assert blackboard.read("requests") == (pause,)
    root.tick_once()
    desk.after_tick("tip")
    assert pause.pending  # the taker runs: it answers when it has acted
    root.stop(py_trees.common.Status.INVALID)
    desk.after_tick("Landing: on the way down")
    assert pause.verdict is Verdict.REFUSED and pause.reason == \
        "the mission is not being flown now (Landing: on the way down)"


def test_while_an_emergency_is_in_charge_every_change_is_refused_at_once():
    inbox, desk, _ = _desk()
    blackboard.write("emergency", ("battery_low",))
    blackboard.write("emergency_detail", {"battery_low": "24 % < 25 %"})
    req = inbox.submit(RequestKind.ADD_POIS, "test", pois=())
    desk.before_tick()
    assert req.reason == "emergency battery_low is in charge (24 % < 25 %)" and blackboard.read("requests") == ()


def test_a_tree_without_a_taker_refuses_changes_and_still_takes_inputs():
    root = py_trees.behaviours.Running("Hover")
    inbox, desk, _ = _desk(root)
    req = inbox.submit(RequestKind.SKIP, "test", poi=2)
    desk.before_tick()
    assert req.verdict is Verdict.REFUSED and "no leaf that changes the mission" in req.reason


def test_a_flood_is_refused_beyond_the_pending_limit_and_every_request_is_answered_at_the_end():
    inbox, desk, _root = _desk()
    inbox.max_pending = 3
    woken = threading.Event()
    inbox.on_new = woken.set
    reqs = [inbox.submit(RequestKind.RESUME, "test") for _ in range(5)]
    assert woken.is_set()
    assert [r.pending for r in reqs] == [True, True, True, False, False]
    assert reqs[3].reason == "3 requests are waiting for the tree already (at most 3)"
    desk.close("the run has ended")
    assert all(r.verdict is Verdict.REFUSED for r in reqs) and reqs[0].reason == "the run has ended"
    assert reqs[0].wait(0) and inbox.find(reqs[0].id) is reqs[0]
