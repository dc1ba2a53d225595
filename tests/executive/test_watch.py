"""The live view: redrawn when what it shows changes, never on a pipe."""

import io

import py_trees

from executive.mission.types import Progress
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
