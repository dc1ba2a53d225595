"""The outputs the executive reads (the summary, the flight log, the onboard API, --resume) are found by the role
their leaf's port declares, through the tree's remapping: a port named otherwise, or remapped, is still found."""

import json

import py_trees

from behaviours.base import Leaf
from behaviours.base import Status as LeafStatus
from executive.api.state import FlightState
from executive.flight.resume import read_reached
from executive.mission.pois import PoiSource
from executive.mission.progress import Progress
from executive.mission.route.solver import RoutePlan
from executive.schema.ports import Output, updates, writes
from executive.tree import blackboard
from executive.tree.blackboard import MissionContext
from executive.tree.flight_log import JsonLinesLog
from executive.tree.outputs import Outputs, output_keys
from executive.tree.runner import Aircraft, Runner
from executive.tree.ticks import TickTiming
from tests.fakes import FakeVehicle, snapshot


class SurveyMonitor(Leaf):
    """A plugin's monitor: its progress under a key of its own name, declared as the flight's progress."""

    ports = (updates("progress", "survey_progress", "PoIs reached", of=Progress, role=Output.PROGRESS),)

    def update(self):
        self.bb.progress = Progress(2, 3, 4, reached=(1, 2))
        return LeafStatus.SUCCESS


class Planner(Leaf):
    """A plugin's planner: the route's order under its own key, flown 3, 1, 2 (the PoIs as read)."""

    ports = (writes("order", "flight_order", "the order flown", of=RoutePlan, role=Output.ROUTE),)

    def update(self):
        self.bb.order = RoutePlan((2, 0, 1), 100.0, False, "as-given")
        return LeafStatus.SUCCESS


class Clock:
    t = 0.0

    def __call__(self):
        return self.t

    def wait(self, event, timeout):
        self.t += timeout
        return False


def _fly(tmp_path, **remaps):
    blackboard.reset()
    root = py_trees.composites.Sequence("Mission", memory=True, children=[
        Planner("Plan", **{k: v for k, v in remaps.items() if k == "order"}),
        SurveyMonitor("Monitor", **{k: v for k, v in remaps.items() if k == "progress"})])
    log = tmp_path / "f.jsonl"
    state = FlightState("m")
    clock = Clock()
    # The run closes its log.
    runner = Runner(root, MissionContext("m", PoiSource(inline=())), Aircraft(lambda: snapshot(time=clock.t),
                    FakeVehicle()), TickTiming(10.0, clock, clock.wait), jsonl=JsonLinesLog(open(log, "w")),  # noqa: SIM115
                    views=[state])
    return runner.run(), state.document(), log


def test_a_port_of_another_name_or_remapped_gives_the_same_summary_api_and_resume(tmp_path):
    for remaps in ({}, {"progress": "p2", "order": "o2"}):
        result, document, log = _fly(tmp_path, **remaps)
        assert (result.pois_reached, result.pois_total) == (2, 3), remaps
        assert result.route is not None and result.route["order"] == [3, 1, 2], remaps  # numbered as in the file
        assert result.pois_done == (1, 3), remaps  # flown 1st and 2nd: the PoIs read 3rd and 1st
        # The API numbers them as the summary does (it gave the flight's order, [1, 2], which a fleet's coordinator
        # took for the file's).
        assert document["progress"]["pois_reached"] == 2 and document["progress"]["reached"] == [1, 3], remaps
        records = [json.loads(line) for line in log.read_text().splitlines()]
        board = {k: v for r in records for k, v in (r.get("blackboard") or {}).items()}
        assert board["progress"]["reached"] == [1, 2] and board["route"]["order"] == [2, 0, 1]
        # A flight killed before its summary: --resume reads its last progress through its route's order.
        log.write_text("".join(json.dumps(r) + "\n" for r in records if "summary" not in r))
        assert read_reached(log).done == (1, 3), remaps


def test_outputs_are_keyed_by_role_under_the_tree_s_keys():
    blackboard.reset()
    root = py_trees.composites.Sequence("Mission", memory=True, children=[
        SurveyMonitor("Monitor", progress="p2"), Planner("Plan")])
    assert output_keys(root) == {Output.PROGRESS: ("p2",), Output.ROUTE: ("flight_order",)}
    blackboard.write("p2", Progress(1, 3, 2))
    outputs = Outputs(root)
    assert outputs.get(Output.PROGRESS) == Progress(1, 3, 2)
    assert outputs.get(Output.UPLOAD) is None  # no leaf writes one: read under its own name, found nowhere
    assert set(outputs.logged()) == {"transfer_progress", "progress", "emergency", "route", "mission_plan",
                                     "mission_changes"}
