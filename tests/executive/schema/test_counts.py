"""One PoI is "1 PoI" (issue 31: "1 PoIs" in the summary line, check, show and the console's progress)."""

import logging

from behaviours import MonitorMission
from executive.cli.main import main
from executive.mavlink.mission_items import MissionItem
from executive.mission.types import MissionPlan
from executive.schema.counts import counted, noun_for
from executive.tree.outcome import Outcome
from executive.tree.run_result import RunResult
from tests.conftest import ROOT
from tests.fakes import flying


def test_counted():
    assert [counted(n, "PoI") for n in (0, 1, 2)] == ["0 PoIs", "1 PoI", "2 PoIs"]
    assert counted(1, "rally point") == "1 rally point" and noun_for(1, "PoI") == "PoI"


def _one_poi(tmp_path):
    (tmp_path / "p.csv").write_text("lat,lon\n-30.0724,-51.1194\n")
    m = tmp_path / "m.yaml"
    m.write_text(f"name: one\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: {{file: p.csv}}\n"
                 "parameters: {altitude_m: 20}\n")
    return m


def test_check_and_show_say_1_poi(tmp_path, capsys):
    m = _one_poi(tmp_path)
    assert main(["check", str(m), "--home=-30.072,-51.12"]) == 0
    out = capsys.readouterr()
    assert ": 1 PoI, " in out.out + out.err and "1 PoIs" not in out.out + out.err
    assert main(["show", str(tmp_path / "p.csv")]) == 0
    assert "csv, 1 PoI" in capsys.readouterr().out


def test_the_summary_line_and_the_progress_say_1_poi(board, caplog):
    assert "(1/1 PoI, 3.0 s)" in RunResult(Outcome.COMPLETED, "mission completed", 1, 1, duration_s=3.0).line()
    caplog.set_level(logging.INFO, logger="bt_exec.behaviours")
    board.put("mission_plan", MissionPlan(tuple(MissionItem(16) for _ in range(4)), (2,), 3, True))
    board.set(flying(mission_current_seq=3, mission_reached=(1, 2)))
    b = MonitorMission()
    board.tick(b)
    assert "1/1 PoI reached" in caplog.text and b.feedback_message == "final item under way, 1/1 PoI reached"
