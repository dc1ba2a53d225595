"""Flights on the stepped clock (``--sim-clock stepped``): the executive and the simulator in one thread on one
simulated time, so that a flight runs as fast as the CPU allows and the same seed flies the same flight."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys

import pytest

from executive.cli.main import main
from executive.schema import clock
from tests.conftest import ROOT

SURVEY = str(ROOT / "missions" / "survey.yaml")

pytestmark = pytest.mark.slow


def _fly(tmp_path, name, *args, hash_seed="0"):
    proc = subprocess.run(
        [sys.executable, "-m", "executive.cli", "run", SURVEY, "--sim", "--sim-clock", "stepped", "--json",
         "--log", str(tmp_path / f"{name}.jsonl"), "--tlog", str(tmp_path / f"{name}.tlog"), *args],
        capture_output=True, text=True, timeout=120, cwd=ROOT, env={**os.environ, "PYTHONHASHSEED": hash_seed})
    return proc.returncode, json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


def test_the_survey_flies_on_the_stepped_clock_in_simulated_time(tmp_path):
    code, summary, err = _fly(tmp_path, "a")
    assert code == 0 and summary["result"] == "completed", err[-2000:]
    assert summary["pois_reached"] == 10 and summary["landed_at"] == "home"
    assert summary["duration_s"] > 120  # simulated seconds: take-off, about 1 km at 10 m/s, the landing
    first = json.loads((tmp_path / "a.jsonl").read_text().splitlines()[0])
    assert 0 <= first["time"] - clock.STEPPED_EPOCH < 60  # the flight's own date, not the machine's


def test_the_same_seed_flies_the_same_flight_message_for_message(tmp_path):
    faults = ["--sim-seed", "7", "--sim-fault", "loss:0.05", "--sim-fault", "battery:22@120"]
    code_a, a, _ = _fly(tmp_path, "a", *faults, hash_seed="1")
    code_b, b, _ = _fly(tmp_path, "b", *faults, hash_seed="2")  # another process, other string hashes
    assert code_a == code_b == 1 and a["emergency"] == "battery_low"
    a.pop("tick_ms"), b.pop("tick_ms")  # the only figure of the machine's: what a tick cost in CPU
    assert a == b
    assert (tmp_path / "a.tlog").read_bytes() == (tmp_path / "b.tlog").read_bytes()
    _code_c, _c, _ = _fly(tmp_path, "c", "--sim-seed", "8", "--sim-fault", "loss:0.05", "--sim-fault",
                        "battery:22@120")
    assert (tmp_path / "c.tlog").read_bytes() != (tmp_path / "a.tlog").read_bytes()  # another seed, other losses


def test_the_stepped_clock_refuses_a_speedup_and_the_api_and_gives_the_machine_clock_back(tmp_path, capsys):
    assert main(["run", SURVEY, "--sim", "--sim-clock", "stepped", "--speedup", "20"]) == 2
    assert "--speedup: the stepped clock runs as fast as the CPU allows" in capsys.readouterr().err
    assert main(["run", SURVEY, "--sim", "--sim-clock", "stepped", "--api", "127.0.0.1:0"]) == 2
    assert main(["run", SURVEY, "--sim", "--sim-clock", "stepped", "--sim-fault", "battery:5@60", "--json"]) == 1
    assert not clock.stepped() and abs(clock.wall() - __import__("time").time()) < 1


def test_a_run_that_raises_on_the_stepped_clock_keeps_its_buffered_logs_and_unhooks_its_events(tmp_path, monkeypatch):
    # The stepped clock buffers both logs until they close: a run that raises must still close them whole.
    from executive.campaign.logs import read_tlog
    from executive.tree import flight_log
    from executive.tree.recorder import FlightRecorder

    real = FlightRecorder.record

    def record(self, tick, snapshot, elapsed, *args, **kwargs):
        if tick == 300:
            raise RuntimeError("a bug in the flight log's record")
        return real(self, tick, snapshot, elapsed, *args, **kwargs)

    monkeypatch.setattr(FlightRecorder, "record", record)
    with pytest.raises(RuntimeError, match="flight log's record"):
        main(["run", SURVEY, "--sim", "--sim-clock", "stepped", "--log", str(tmp_path / "f.jsonl"),
              "--tlog", str(tmp_path / "f.tlog")])
    lines = (tmp_path / "f.jsonl").read_text().splitlines()
    assert "header" in json.loads(lines[0]) and 200 < json.loads(lines[-1])["tick"] < 300  # all before the raise
    tlog = read_tlog(tmp_path / "f.tlog")
    assert tlog.whole and len(tlog.packets) > 100, tlog.problem
    assert not clock.stepped()
    for name in flight_log.EVENT_LOGGERS:
        assert not [h for h in logging.getLogger(name).handlers if isinstance(h, flight_log.EventHandler)]


def test_a_timeout_node_times_by_the_flight_s_own_clock_and_repeats_byte_for_byte(tmp_path):
    # MonitorMission under a 60 s timeout: the survey needs over 120 simulated seconds, so the timeout fires at
    # 60 s of the flight's own time. Timed by the machine's clock (py_trees' Timeout) it never fired on the
    # stepped clock, which flies the whole survey in a second or two of wall time.
    import shutil

    import yaml

    shutil.copytree(ROOT / "trees", tmp_path / "trees")
    tree = (tmp_path / "trees" / "survey.yaml").read_text()
    assert tree.count("                  - MonitorMission\n") == 1
    (tmp_path / "trees" / "survey.yaml").write_text(tree.replace(
        "                  - MonitorMission\n",
        "                  - timeout: {seconds: 60, child: MonitorMission}\n"))
    mission = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    mission["tree"] = str(tmp_path / "trees" / "survey.yaml")
    mission["pois"]["file"] = str(ROOT / "missions" / mission["pois"]["file"])
    (tmp_path / "timed.yaml").write_text(yaml.safe_dump(mission))
    runs = []
    for name, hash_seed in (("a", "1"), ("b", "2")):
        proc = subprocess.run(
            [sys.executable, "-m", "executive.cli", "run", str(tmp_path / "timed.yaml"), "--sim", "--sim-clock",
             "stepped", "--json", "--log", str(tmp_path / f"{name}.jsonl"), "--tlog", str(tmp_path / f"{name}.tlog")],
            capture_output=True, text=True, timeout=120, cwd=ROOT, env={**os.environ, "PYTHONHASHSEED": hash_seed})
        runs.append((proc.returncode, json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr))
    (code_a, a, err), (code_b, b, _) = runs
    assert code_a == 1 and a["result"] == "aborted" and a["pois_reached"] < 10, err[-2000:]
    assert any('"timed out after 60 s"' in line for line in (tmp_path / "a.jsonl").read_text().splitlines())
    a.pop("tick_ms"), b.pop("tick_ms")
    assert a == b and code_a == code_b
    assert (tmp_path / "a.tlog").read_bytes() == (tmp_path / "b.tlog").read_bytes()
