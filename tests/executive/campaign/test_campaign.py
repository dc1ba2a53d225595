"""``bt-exec campaign``: random-fault flights on the local pool and on Ray, each checked from its own logs; a
deliberately broken executive caught with the seeds of the flights it breaks; a seed flown again, the same verdict;
a stopped campaign resumed."""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from executive.cli.main import main
from tests.conftest import ROOT

pytestmark = [pytest.mark.slow, pytest.mark.timeout(300)]

SURVEY = ROOT / "missions" / "survey.yaml"

# A test-only fault: after the battery-low RTL has brought the vehicle down and disarmed, it arms again.
REARM = '''
from behaviours.base import Leaf, Status


class RearmAfterLanding(Leaf):
    """A bug on purpose: arms the vehicle again once it is down. SUCCESS when answered."""

    acts = True

    def initialise(self) -> None:
        self._request = self.vehicle.arm()

    def update(self) -> Status:
        return Status.SUCCESS if self._request.finished else Status.RUNNING
'''


def _broken_mission(folder: Path) -> Path:
    """The flagship survey, its battery-low branch followed by RearmAfterLanding."""
    (folder / "rearm.py").write_text(REARM)
    emergency = (ROOT / "trees" / "emergency.yaml").read_text()
    low = "              debounce_s: $battery_debounce_s\n          child: ReturnToLaunch\n"
    assert emergency.count(low) == 1  # the battery-low guard's (critical's child is LandNow)
    broken = emergency.replace(low, "              debounce_s: $battery_debounce_s\n          child:\n"
                               "            sequence:\n              memory: true\n"
                               "              children: [ReturnToLaunch, RearmAfterLanding]\n")
    (folder / "emergency.yaml").write_text("leaves: [rearm.py]\n" + broken)
    survey = (ROOT / "trees" / "survey.yaml").read_text()
    (folder / "survey.yaml").write_text(survey)
    mission = SURVEY.read_text().replace("tree: ../trees/survey.yaml", f"tree: {folder / 'survey.yaml'}")
    mission = mission.replace("file: path.poi", f"file: {ROOT / 'missions' / 'path.poi'}")
    (folder / "broken.yaml").write_text(mission)
    return folder / "broken.yaml"


def _campaign(tmp_path, name, mission, *args):
    out = tmp_path / name
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "campaign", str(mission), "-o", str(out), *args],
                          capture_output=True, text=True, timeout=280, cwd=ROOT)
    report = json.loads((out / "campaign.json").read_text()) if (out / "campaign.json").exists() else None
    return proc, report, out


def test_a_campaign_on_the_local_pool_checks_every_flight_and_resumes_where_it_stopped(tmp_path):
    proc, report, out = _campaign(tmp_path, "c", SURVEY, "--flights", "16", "--seed", "3", "--workers", "2")
    assert report is not None, proc.stderr[-3000:]
    assert proc.returncode == 0 and report["violations"] == [], json.dumps(report["violations"], indent=1)
    assert report["flights"] == 16 and sum(report["by_outcome"].values()) == 16
    assert report["engine"] == "local pool" and report["workers"] == 2
    assert len(report["by_outcome"]) >= 2 and len(report["by_fault_class"]) >= 5  # the faults bite
    assert "critical_to_land_ms" in report["measures"] or "low_to_rtl_ms" in report["measures"]
    flights = sorted((out / "flights").iterdir())
    assert len(flights) == 16 and all({"flight.jsonl", "flight.tlog", "result.json", "mission.yaml"}
                                      <= {f.name for f in d.iterdir()} for d in flights)
    assert (out / "campaign.html").read_text().count("<tr>") > 10
    assert main(["replay", str(flights[0] / "flight.jsonl")]) == 0  # each flight replays from its own logs
    # Resumed with more flights: the 16 are kept, 4 more flown; then nothing is left to fly.
    proc, report, _ = _campaign(tmp_path, "c", SURVEY, "--flights", "20", "--seed", "3", "--workers", "2")
    assert "resuming: 16 of 20 flights already flown" in proc.stderr and report["flown_now"] == 4
    assert report["flights"] == 20
    # Another seed in the same folder is refused, nothing flown.
    proc, _, _ = _campaign(tmp_path, "c", SURVEY, "--flights", "20", "--seed", "4")
    assert proc.returncode == 2 and "holds a campaign of other settings (seed 3)" in proc.stderr


def test_a_deliberately_broken_executive_is_caught_with_the_seeds_it_breaks_and_each_flies_again_the_same(tmp_path):
    mission = _broken_mission(tmp_path)
    proc, report, out = _campaign(tmp_path, "b", mission, "--flights", "8", "--seed", "11", "--faults",
                                  "battery=1", "--world", "mission", "--workers", "2")
    assert report is not None, proc.stderr[-3000:]
    records = [json.loads(p.read_text()) for p in sorted(out.glob("flights/*/result.json"))]
    low = {r["flight"]["seed"] for r in records if (r["summary"] or {}).get("emergency") == "battery_low"}
    caught = {v["seed"] for v in report["violations"] if v["rule"] == "one_arm_one_start"}
    assert low and caught == low, (low, report["violations"])  # exactly the flights whose RTL came back down
    assert proc.returncode == 1 and "re-armed" not in proc.stdout and "after the vehicle landed" in proc.stdout
    # The command a violation gives flies exactly that flight again: the same summary, the same verdict.
    first = next(v for v in report["violations"] if v["rule"] == "one_arm_one_start")
    argv = shlex.split(first["command"])
    assert argv[:2] == ["bt-exec", "run"] and "--sim-seed" in argv
    again = subprocess.run([sys.executable, "-m", "executive.cli", *argv[1:], "--json"], capture_output=True,
                           text=True, timeout=120, cwd=tmp_path)
    summary = json.loads(again.stdout.strip().splitlines()[-1])
    record = json.loads((Path(first["folder"]) / "result.json").read_text())
    summary.pop("tick_ms"), record["summary"].pop("tick_ms")
    assert summary == record["summary"]
    flown = tmp_path / f"again-{first['flight']}.tlog"
    assert flown.read_bytes() == (Path(first["folder"]) / "flight.tlog").read_bytes()


def test_ray_on_this_machine_flies_the_same_flights_as_the_local_pool(tmp_path):
    pytest.importorskip("ray", reason="Ray comes with the campaign extra (and the test extra)")
    args = ("--flights", "6", "--seed", "5", "--workers", "2")
    _local, _a, out_a = _campaign(tmp_path, "local", SURVEY, *args)
    ray, b, out_b = _campaign(tmp_path, "ray", SURVEY, *args, "--ray")
    assert b is not None and b["engine"] == "Ray", ray.stderr[-3000:]
    assert b["workers"] == 2

    def verdicts(folder):
        out = []
        for p in sorted(folder.glob("flights/*/result.json")):
            r = json.loads(p.read_text())
            (r["summary"] or {}).pop("tick_ms", None)
            out.append((r["flight"], r["exit_code"], r["summary"], r["violations"]))
        return out
    assert verdicts(out_a) == verdicts(out_b)
    assert [p.read_bytes() for p in sorted(out_a.glob("flights/*/flight.tlog"))] == \
        [p.read_bytes() for p in sorted(out_b.glob("flights/*/flight.tlog"))]


def test_bad_campaign_input_is_exit_2_before_any_flight(tmp_path, capsys):
    assert main(["campaign", str(SURVEY), "--faults", "warp", "-o", str(tmp_path / "x")]) == 2
    assert "unknown fault class 'warp'" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ntree: nowhere.yaml\n")
    assert main(["campaign", str(bad), "-o", str(tmp_path / "y")]) == 2
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_found_by_a_px4_campaign_a_late_item_reached_still_confirms_its_poi(tmp_path):
    """Found by seed 1, flight 3 on PX4 (8 % garbage; on 10 ms steps), now flown as seed 3, flight 17 (15 % loss;
    on 25 ms steps, where the first no longer shows it): the last PoI's MISSION_ITEM_REACHED (PX4 sends it with the
    RTL's seq, 10 times a second apart) came after MonitorMission had ended at the final item; the summary called
    the PoI unconfirmed while the tlog showed the autopilot had reached it (rule pois_accounted)."""
    from executive.campaign.flight import CampaignMission, fly
    from executive.campaign.schedule import DEFAULT_RATES, MissionLimits, draw
    mission = CampaignMission.read(SURVEY)
    spec = draw(3, 17, DEFAULT_RATES, MissionLimits.of(mission.parameters), True, "px4")
    assert any(f.startswith("loss:") for f in spec.faults), spec  # the flight the campaign found
    record = fly(mission, spec, tmp_path / "f", "px4")
    # The case arose: MonitorMission's progress had the final PoI unconfirmed, and the late MISSION_ITEM_REACHED
    # confirmed it in what the flight log (and the API) show from then on...
    lines = (tmp_path / "f" / "flight.jsonl").read_text().splitlines()
    progress = [r["blackboard"]["progress"] for r in map(json.loads, lines) if "progress" in r.get("blackboard", {})]
    assert [len(spec.pois)] in [p["pois_unconfirmed"] for p in progress], progress
    assert progress[-1]["pois_unconfirmed"] == [], progress[-1]
    # ... and the summary counts it reached, as the tlog says.
    assert record["violations"] == [] and record["summary"]["pois_unconfirmed"] == [], record
    assert record["summary"]["pois_reached"] == len(spec.pois)
