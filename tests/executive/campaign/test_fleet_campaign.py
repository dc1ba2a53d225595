"""``bt-exec campaign FLEET.yaml``: random fleet missions, each checked from its own run folder, a report with
every violation's replay command, resumed where it stopped; on the stepped target, the same report again."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from executive.campaign.fleet_campaign import default_target
from executive.campaign.fleet_report import summarise
from executive.cli.main import main
from tests.conftest import ROOT

FLEET = ROOT / "missions" / "fleet.yaml"


def _campaign(tmp_path, name, *args, timeout=560, fleet=FLEET):
    out = tmp_path / name
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "campaign", str(fleet), "-o", str(out), "--json",
                           *args], capture_output=True, text=True, timeout=timeout, cwd=ROOT)
    report = json.loads((out / "campaign.json").read_text()) if (out / "campaign.json").exists() else None
    return proc, report, out


def test_bad_fleet_campaign_input_is_exit_2_before_any_mission(tmp_path, capsys):
    for args, said in ((["--world", "mission"], "--world are a flight campaign's"),
                       (["--faults", "wind"], "set the simulator's parameters"),
                       (["--faults", "dropout=3"], "outside 0 to 1"),
                       (["--vehicles", "9"], "expected 2 to 8")):
        assert main(["campaign", str(FLEET), "-o", str(tmp_path / "c"), *args]) == 2
        assert said in capsys.readouterr().err
    assert not (tmp_path / "c" / "missions").exists()


def test_the_report_counts_outcomes_measures_and_gives_each_violation_its_replay():
    def record(n, result, violations=(), measures=None):
        return {"mission": {"number": n, "seed": 5, "vehicles": 3, "classes": ["dropout:battery", "alpha:loss"]},
                "summary": {"result": result, "exit_code": 0 if result == "completed" else 1},
                "violations": list(violations), "measures": measures or {},
                "command": f"bt-exec campaign fleet.yaml --seed 5 --only {n}", "folder": f"m/{n}"}
    broken = {"rule": "separation", "vehicle": "bravo", "detail": "alpha and bravo 4.0 m apart", "t": 61.5}
    report = summarise([record(2, "incomplete", [broken], {"reallocation_s": [0.4, 1.2], "min_separation_m": 4.0}),
                        record(1, "completed", (), {"reallocation_s": [0.8], "makespan_ratio": 1.1,
                                                    "min_separation_m": 30.0})], {"seed": 5})
    assert report["missions"] == 2 and [m["mission"] for m in report["by_mission"]] == [1, 2]
    assert report["by_outcome"] == {"completed (exit 0)": 1, "incomplete (exit 1)": 1}
    assert report["by_fault_class"]["loss"]["missions"] == 2 and "dropout:battery" in report["by_fault_class"]
    assert report["measures"]["reallocation_s"]["n"] == 3 and report["measures"]["min_separation_m"]["min"] == 4.0
    assert report["violations_by_rule"]["separation"] == 1 and report["missions_with_violations"] == 1
    v = report["violations"][0]
    assert (v["mission"], v["vehicle"], v["t"]) == (2, "bravo", 61.5) and "--only 2" in v["command"]


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_a_small_fleet_campaign_checks_every_mission_and_resumes(tmp_path):
    """Two missions of two vehicles each, no fault: each flown into its run folder, checked, kept; the same
    command again flies nothing. On the process target (before the stepped one) it takes minutes."""
    args = ["--flights", "2", "--seed", "3", "--vehicles", "2", "--faults", "none", "--workers", "2"]
    proc, report, out = _campaign(tmp_path, "c", *args)
    assert report is not None, proc.stderr
    assert report["missions"] == 2 and report["target"] == default_target()
    for m in (1, 2):
        folder = out / "missions" / f"{m:06d}"
        for name in ("result.json", "world.json", "fleet.yaml", "coordinator.jsonl", "coordinator.json",
                     "summary.json", "alpha.tlog", "alpha.flight.jsonl"):
            assert (folder / name).exists(), (m, name, sorted(p.name for p in folder.iterdir()))
    assert json.loads(proc.stdout)["missions"] == 2
    assert proc.returncode == (1 if report["violations"] else 0), proc.stderr
    for v in report["violations"]:
        assert f"--only {v['mission']}" in v["command"] and "--seed 3" in v["command"], v
    again, report_again, _ = _campaign(tmp_path, "c", *args)
    assert "resuming: 2 of 2 missions already flown" in again.stderr
    assert report_again["by_mission"] == report["by_mission"] and report_again["flown_now"] == 0


@pytest.mark.slow
@pytest.mark.timeout(600)
@pytest.mark.skipif(default_target() != "stepped",
                    reason="needs the stepped fleet target (executive.campaign.stepped_fleet)")
def test_a_fleet_campaign_on_the_stepped_clock_repeats(tmp_path):
    """The same seed twice, in two processes: the same report (outcomes, rules, measures) and the same tlogs.
    The first allocation's search is given 30 s, so that its solution limit on the stepped clock, not the
    machine's load, ends it (with the flagship fleet's 1 s, a loaded machine ended it sooner in one run of two)."""
    fleet = tmp_path / "fleet.yaml"
    fleet.write_text(FLEET.read_text().replace("mission: survey.yaml", f"mission: {ROOT / 'missions' / 'survey.yaml'}")
                     .replace("file: path.poi", f"file: {ROOT / 'missions' / 'path.poi'}")
                     .replace("time_limit_s: 1 ", "time_limit_s: 30 "))
    assert "time_limit_s: 30" in fleet.read_text()
    args = ["--flights", "2", "--seed", "11", "--vehicles", "3", "--workers", "2", "--fleet-target", "stepped"]
    _, first, out_a = _campaign(tmp_path, "a", *args, fleet=fleet)
    _, second, out_b = _campaign(tmp_path, "b", *args, fleet=fleet)
    assert first is not None and second is not None
    for key in ("by_outcome", "by_fault_class", "measures", "violations_by_rule", "by_mission"):
        assert first[key] == second[key], key
    def violations(report: dict, out: Path) -> list[dict]:  # a detail may name a file in its own campaign's folder
        return [{k: str(v[k]).replace(str(out), "OUT") for k in ("mission", "rule", "vehicle", "detail", "t")}
                for v in report["violations"]]
    assert violations(first, out_a) == violations(second, out_b)
    for tlog in sorted((out_a / "missions").rglob("*.tlog")):
        assert tlog.read_bytes() == (out_b / tlog.relative_to(out_a)).read_bytes(), tlog
