"""The live view: redrawn when what it shows changes, never on a pipe."""

import io

import py_trees
import pytest

from executive.mission.progress import Progress
from executive.review.watch import CLEAR, LiveView, progress_bar, status_line
from tests.fakes import flying, snapshot


class Tty(io.StringIO):
    def isatty(self):
        return True


def _tree():
    a, b = py_trees.behaviours.Success("ReadPOIs"), py_trees.behaviours.Running("MonitorMission")
    root = py_trees.composites.Sequence("Mission", memory=True, children=[a, b])
    root.tick_once()
    return root


def test_only_on_a_terminal():
    assert LiveView.for_terminal(io.StringIO()) is None
    assert isinstance(LiveView.for_terminal(Tty()), LiveView)


def test_redrawn_when_what_it_shows_changes_not_every_tick():
    out, clock = Tty(), [0.0]
    view = LiveView(out, clock=lambda: clock[0])
    root = _tree()
    values = {"progress": Progress(3, 10, 4), "transfer_progress": None, "emergency": ()}
    assert view.update(root, flying(battery_remaining_pct=80.0), values)
    text = out.getvalue()
    assert text.startswith(CLEAR) and "MonitorMission" in text and "ReadPOIs" in text
    assert "mode AUTO | ARMED | battery 80 % | alt 40 m | link OK | PoIs 3/10" in text
    for _ in range(5):
        clock[0] += 1.0
        assert not view.update(root, flying(battery_remaining_pct=80.2, alt_rel_m=40.3), values)  # same picture
    clock[0] += 1.0
    assert view.update(root, flying(battery_remaining_pct=60.0), dict(values, emergency=("battery_low",)))
    assert "EMERGENCY battery_low" in out.getvalue() and view.redraws == 2


def test_no_more_than_a_few_redraws_a_second():
    out, clock = Tty(), [0.0]
    view = LiveView(out, clock=lambda: clock[0])
    root = _tree()
    assert view.update(root, snapshot(battery_remaining_pct=90.0), {})
    clock[0] += 0.1
    assert not view.update(root, snapshot(battery_remaining_pct=80.0), {})
    clock[0] += 0.2
    assert view.update(root, snapshot(battery_remaining_pct=70.0), {})


def test_upload_progress_bar():
    assert progress_bar(7, 14, 10) == "[#####-----] 7/14"
    line = status_line(snapshot(), {"transfer_progress": (3, 13)})
    assert "upload [#####---------------] 3/13" in line
    assert "upload" not in status_line(snapshot(), {"transfer_progress": (13, 13)})  # done: no bar


def _survey_tree(running: tuple[str, ...]):
    """The survey's real tree, every node with a long feedback, those named running RUNNING, the rest FAILURE."""
    from executive.cli.inputs import leaves
    from executive.flight.mission_file import load_mission
    from tests.conftest import ROOT
    root = load_mission(ROOT / "missions" / "survey.yaml", leaves()).build()
    for node in root.iterate():
        node.status = py_trees.common.Status.RUNNING if node.name in running or running == ("*",) \
            else py_trees.common.Status.FAILURE
        node.feedback_message = f"{node.name} says something long about what it is doing now " * 3
    return root


@pytest.mark.parametrize("running", [("Survey", "Mission", "Once", "Preflight", "UploadMission"),
                                     ("Survey", "Mission", "Flying", "To the ground", "MonitorMission",
                                      "ChangeMission"),
                                     ("Survey", "Emergencies", "battery_low", "ReturnToLaunch"),
                                     ("*",)])
@pytest.mark.parametrize("size", [(80, 24), (60, 12)])
def test_it_fits_the_terminal(running, size):
    """Issue 31: on the survey's tree it drew 37 lines of up to 120 columns, past an 80x24 terminal."""
    out = Tty()
    view = LiveView(out, size=lambda: size)
    values = {"progress": Progress(3, 10, 4), "transfer_progress": (3, 13), "emergency": ("battery_low",)}
    assert view.update(_survey_tree(running), flying(battery_remaining_pct=80.0), values)
    lines = out.getvalue().removeprefix(CLEAR).removesuffix("\n").split("\n")
    assert len(lines) < size[1] and max(len(line) for line in lines) < size[0], "\n".join(lines)
    text = "\n".join(lines)
    assert "EMERGENCY battery_low" in text and "PoIs 3/10" in text
    for name in running:
        assert name in text or name == "*"


def test_the_size_is_the_terminal_s_or_80x24():
    from executive.review.watch import terminal_size
    assert terminal_size(io.StringIO()) == (80, 24)  # no file descriptor: what a terminal that says nothing is
