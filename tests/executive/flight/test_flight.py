"""A Flight: the one place a flight is assembled, flown in this process as ``bt-exec run`` flies it."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import pytest

from executive.campaign.stepped import SteppedFlight
from executive.flight.flight import Flight, FlightError
from executive.flight.leaves import leaves
from executive.flight.mission_file import load_mission
from executive.flight.options import FlightOptions
from executive.tree.outcome import Outcome
from tests.conftest import ROOT

SURVEY = ROOT / "missions" / "survey.yaml"


def test_what_cannot_be_flown_is_said_before_anything_connects(tmp_path):
    mission = load_mission(SURVEY, leaves())
    with pytest.raises(FlightError, match=r"--log .*No such file or directory"):
        Flight(mission, FlightOptions(connect="udpout:127.0.0.1:9", log=str(tmp_path / "no" / "f.jsonl"))).fly()
    nowhere = load_mission(SURVEY, leaves())
    nowhere.connection = dataclasses.replace(nowhere.connection, url="")
    with pytest.raises(FlightError, match="no connection url; give --connect URL") as caught:
        Flight(nowhere, FlightOptions()).fly()
    assert caught.value.exit_code == 2


def test_a_resumed_flight_with_every_poi_reached_has_nothing_left_to_fly(tmp_path):
    from executive.mission.types import poi_digest

    mission = load_mission(SURVEY, leaves())
    assert mission.document is not None
    log = tmp_path / "done.jsonl"
    log.write_text(json.dumps({"t": 0, "tick": 0, "header": {"mission": mission.name, "pois_digest": poi_digest(
        mission.document.pois)}}) + "\n" + json.dumps({"tick": 9, "summary": {"pois_done": list(range(1, 11))}}) + "\n")
    end = Flight(mission, FlightOptions(resume=str(log))).nothing_left()
    assert end is not None and end.result.result == Outcome.COMPLETED and end.exit_code == 0
    assert end.line.startswith(f"completed: every PoI was reached by the flight of {log}: nothing left to fly")
    assert Flight(mission, FlightOptions()).nothing_left() is None


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_flight_in_this_process_is_the_flight_bt_exec_run_flies_byte_for_byte(tmp_path):
    """On the stepped clock, a Flight here and ``bt-exec run --sim --sim-clock stepped`` in a child process of the
    same seed send and hear the same packets, and end the same."""
    seed = ["--sim-seed", "5", "--sim-fault", "loss:0.03"]
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(SURVEY), "--sim", "--sim-clock",
                           "stepped", *seed, "--json", "--tlog", str(tmp_path / "cli.tlog")],
                          capture_output=True, text=True, timeout=150, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    stepped = SteppedFlight(["--autopilot", "ardupilot", "--fault", "loss:0.03", "--seed", "5"])
    try:
        options = FlightOptions(connect=stepped.url, tlog=str(tmp_path / "here.tlog"))
        end = Flight(load_mission(SURVEY, leaves()), options, stepped).fly()
    finally:
        stepped.close()
    assert end.result.result == Outcome.COMPLETED and end.result.pois_reached == 10
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    here = json.loads(json.dumps(end.result.summary()))
    assert {k: v for k, v in here.items() if k != "tick_ms"} == {k: v for k, v in summary.items() if k != "tick_ms"}
    assert (tmp_path / "here.tlog").read_bytes() == (tmp_path / "cli.tlog").read_bytes()


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_flights_in_turn_over_one_link_each_fly_and_leave_it_open():
    """``fly(link)``: a bench's trials (or any caller's flights in turn) over one link the caller keeps."""
    from executive.flight.connect import open_link
    from executive.mavlink.link_config import LinkConfig

    stepped = SteppedFlight(["--autopilot", "ardupilot", "--seed", "5"])
    link = open_link(LinkConfig(url=stepped.url), stepped)
    try:
        mission = load_mission(SURVEY, leaves())
        ends = [Flight(mission, FlightOptions(), stepped).fly(link) for _ in range(2)]
        assert [e.result.result for e in ends] == [Outcome.COMPLETED] * 2, [e.line for e in ends]
        assert [e.result.pois_reached for e in ends] == [10, 10]
        assert not link._closed
    finally:
        link.close()
        stepped.close()
