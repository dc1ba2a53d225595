"""The summary's durations are the flight's own seconds (issue 31): under `--sim --speedup N` the simulator's
clock, N times the machine's, not the machine's."""

import json

import pytest

from executive.cli.main import main
from executive.flight.flight import on_flight_clock
from executive.tree.outcome import Outcome
from executive.tree.run_result import RunResult
from tests.conftest import ROOT


def test_durations_on_the_flight_s_clock():
    result = on_flight_clock(RunResult(Outcome.COMPLETED, "done", duration_s=12.0, upload_s=0.5), 5.0)
    assert (result.duration_s, result.upload_s) == (60.0, 2.5)
    assert on_flight_clock(RunResult(Outcome.NO_LINK, "x", duration_s=3.0), 2.0).upload_s is None


@pytest.mark.timeout(90)
def test_a_sped_up_simulator_flight_says_the_simulator_s_seconds(capsys):
    # Stopped after 2 s of the machine's clock (--time-limit): at speed-up 20 the flight flew 40 of its own.
    code = main(["run", str(ROOT / "missions" / "survey.yaml"), "--sim", "--speedup", "20", "--time-limit", "2",
                 "--json", "-q"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 1 and "did not end within 2 s" in summary["reason"], summary
    assert summary["duration_s"] >= 39.0, summary
