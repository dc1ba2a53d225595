"""A fleet mission on the stepped clock, in one process (executive.campaign.stepped_fleet): it repeats byte for byte, a
drop-out's PoIs are re-allocated, a killed executive and a restarted coordinator are taken, and every vehicle
ends on the ground."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from executive.campaign.fleet_world import FleetFault, FleetWorld
from executive.campaign.stepped_fleet import SteppedFleet, fly_fleet
from tests.conftest import ROOT

pytest.importorskip("ortools")
pytestmark = pytest.mark.timeout(300)

# Two PoIs each, close to the homes, flown low: a short fleet mission.
WORK = [[-30.0722, -51.1197], [-30.0722, -51.1192], [-30.0725, -51.1197], [-30.0725, -51.1192],
        [-30.0722, -51.1187], [-30.0725, -51.1187]]


def world(faults=(), sim_faults=None, number=1):
    doc = yaml.safe_load((ROOT / "missions" / "fleet.yaml").read_text())
    doc["mission"] = str(ROOT / "missions" / "survey.yaml")
    doc["work"] = WORK
    for k, v in enumerate(doc["vehicles"]):
        v["parameters"] = {**v.get("parameters", {}), "altitude_m": 15 + 5 * k}
    return FleetWorld(3, number, doc, {"charlie": "px4"}, sim_faults or {}, list(faults))


def events(folder):
    return [json.loads(line) for line in (folder / "coordinator.jsonl").read_text().splitlines()]


def flown_files(folder):
    """Every tlog, flight log and the coordinator's log, the run folder's own path taken out (each file names
    it) and the summary's tick_ms (what a tick cost the machine, its one figure not simulated)."""
    out = {}
    for path in sorted(folder.iterdir()):
        if path.suffix in (".tlog", ".jsonl"):
            data = path.read_bytes().replace(str(folder).encode(), b"DIR")
            out[path.name] = re.sub(rb'"tick_ms": \{[^}]*\}', b"", data)
    return out


def on_the_ground(fleet):
    return {name: not v.sim.model.armed and not v.sim.model.flying for name, v in fleet.vehicles.items()}


def fly(w, folder, limit_s=900.0):
    fleet = SteppedFleet.for_world(w, folder, limit_s)
    return fleet, fleet.fly()


def test_a_fleet_mission_repeats_byte_for_byte(tmp_path):
    """Here, and again in another process with other string hashes."""
    a = fly_fleet(world(sim_faults={"bravo": ["loss:0.05"]}), tmp_path / "a", 900)
    again = ("from pathlib import Path; from executive.campaign.stepped_fleet import fly_fleet; "
             "from tests.executive.fleet.test_stepped_fleet import world; "
             f"fly_fleet(world(sim_faults={{'bravo': ['loss:0.05']}}), Path({str(tmp_path / 'b')!r}), 900)")
    subprocess.run([sys.executable, "-c", again], cwd=ROOT, check=True, timeout=200,
                   env=dict(os.environ, PYTHONHASHSEED="12345"))
    assert a["exit_code"] == 0 and a["pois_flown"] == len(WORK), a
    first, second = flown_files(tmp_path / "a"), flown_files(tmp_path / "b")
    assert {"alpha.tlog", "bravo.tlog", "charlie.tlog", "alpha.flight.jsonl", "coordinator.jsonl"} <= set(first)
    assert all(len(data) > 1000 for data in first.values())
    for name in first:
        assert first[name] == second[name], name
    assert (tmp_path / "a" / "summary.json").exists() and (tmp_path / "a" / "executives.json").exists()


def test_a_drop_out_on_battery_is_reallocated_and_every_vehicle_lands(tmp_path):
    fleet, s = fly(world(sim_faults={"alpha": ["battery:24@20"]}), tmp_path)
    dropouts = [e for e in events(tmp_path) if e["kind"] == "dropout"]
    assert [e["vehicle"] for e in dropouts] == ["alpha"]
    assert "battery" in dropouts[0]["message"]
    (realloc,) = [e for e in events(tmp_path) if e["kind"] == "reallocation"]
    taken = sorted(i for x in realloc["sent"] if x["accepted"] for i in x["pois"])  # a refusal is asked again
    assert realloc["left"] and taken == sorted(realloc["left"]), realloc
    assert s["pois_flown"] == s["pois_total"] == len(WORK), s["pois_uncovered"]
    assert all(p["times_flown"] == 1 for p in s["pois"])
    assert all(on_the_ground(fleet).values()), on_the_ground(fleet)
    # alpha, down first, was stepped no more once at rest (its flight over, disarmed): its simulator's time
    # stopped there, while the others flew on.
    assert all(v.at_rest() for v in fleet.vehicles.values())
    flown = {name: v.sim.model.t for name, v in fleet.vehicles.items()}
    assert flown["alpha"] < min(flown["bravo"], flown["charlie"]) - 5.0, flown


def test_a_killed_executive_stops_dead_and_its_autopilot_lands_on_its_own(tmp_path):
    fleet, s = fly(world([FleetFault("executive_killed", 12.0, "bravo")]), tmp_path)
    bravo = next(v for v in s["vehicles"] if v["name"] == "bravo")
    assert bravo["state"] == "dropped_out" and bravo["exit_code"] == -1, bravo
    assert (tmp_path / "bravo.out.json").read_text() == ""  # no summary: killed, as with -9
    last = json.loads((tmp_path / "bravo.flight.jsonl").read_text().splitlines()[-1])
    assert "summary" not in last and last["t"] < 14.0
    assert s["pois_flown"] == s["pois_total"], s["pois_uncovered"]
    assert all(on_the_ground(fleet).values()), on_the_ground(fleet)  # bravo's autopilot flew its mission home
    assert fleet.vehicles["bravo"].api.calls["state"] > 0


def test_a_drop_out_before_the_others_have_a_position_waits_for_them_to_take_its_pois(tmp_path):
    # Fleet campaign seed 7, mission 163: charlie's executive killed before alpha and bravo (ArduCopter: a position
    # 40 s from boot) could plan from a position; asked three times, they refused, and its PoIs went uncovered.
    s = fly(world([FleetFault("executive_killed", 12.0, "charlie")]), tmp_path)[1]
    (realloc,) = [e for e in events(tmp_path) if e["kind"] == "reallocation"]
    assert realloc["waited_s"] > 10 and realloc["uncovered"] == [], realloc
    assert s["pois_flown"] == s["pois_total"] == len(WORK), s["pois_uncovered"]


def test_a_coordinator_restarted_attaches_and_goes_on(tmp_path, monkeypatch):
    """Into a folder named relative to the working directory, as a report's replay command names it
    (``-o again-N``): each vehicle's mission names its gated tree beside it."""
    faults = [FleetFault("coordinator_restart", 5.0, None, duration_s=10.0),
              FleetFault("api_silent", 30.0, "charlie", duration_s=4.0)]
    monkeypatch.chdir(tmp_path)
    fleet, s = fly(world(faults), Path("again-1"))
    kinds = [e["kind"] for e in events(tmp_path / "again-1")]
    assert kinds.count("allocation") == 1 and kinds.count("attach") == 1 and kinds[-1] == "summary"
    times = [e["time"] for e in events(tmp_path / "again-1")]
    attach = times[kinds.index("attach")]
    release = times[kinds.index("release")]
    assert attach - release == pytest.approx(15.0, abs=0.1)  # killed 5 s after the release, back 10 s later
    assert s["exit_code"] == 0 and s["pois_flown"] == len(WORK), s
    assert all(on_the_ground(fleet).values())


def test_the_saves_left_out_where_nothing_reads_them_midway_leave_the_same_run_folder(tmp_path, monkeypatch):
    """Without a coordinator restart nothing reads coordinator.json before the end, so its saves once a second are
    left out (Scheduler.read_midway): the run folder's files at the end are what they were with every save."""
    from executive.fleet.scheduler import Scheduler
    w = world(sim_faults={"alpha": ["battery:24@20"]})
    fly(w, tmp_path / "left-out")
    assert SteppedFleet.for_world(w, tmp_path / "probe").scheduler.read_midway() is False
    monkeypatch.setattr(Scheduler, "read_midway", lambda self: True)
    fly(w, tmp_path / "every")
    for name in ("coordinator.json", "executives.json", "coordinator.jsonl"):
        left_out, every = ((tmp_path / d / name).read_text().replace(str(tmp_path / d), "DIR")
                           for d in ("left-out", "every"))
        assert left_out == every, name
    restarting = world([FleetFault("coordinator_restart", 5.0, None, duration_s=10.0)])
    assert SteppedFleet.for_world(restarting, tmp_path / "probe2").scheduler.read_midway() is True


def test_a_fleet_past_its_limit_is_ended_dead_with_its_saves_once_a_second_back(tmp_path, monkeypatch):
    """Past the limit a fleet may be ended dead, its coordinator stopped before its last save: from the limit on its
    saves once a second are kept (Scheduler.read_midway), as they would be on the disk; every vehicle is ended."""
    from executive.campaign import stepped_fleet
    monkeypatch.setattr(stepped_fleet, "SETTLE_S", 2.0)
    fleet, s = fly(world(), tmp_path, limit_s=25.0)
    assert fleet.ended_dead and s["stepped"]["ended_dead"], s
    assert fleet.scheduler.read_midway() and all(v.done() for v in fleet.vehicles.values())
    assert json.loads((tmp_path / "coordinator.json").read_text())["tracks"]


def test_a_fleet_never_released_ends_at_once_with_a_coordinator_restart_still_to_come(tmp_path):
    """The restart comes a while after the release; a fleet that is not flown has none. Before, the run waited
    for it, its simulators stepped until the limit and past it (minutes of CPU for a campaign's mission)."""
    w = world([FleetFault("coordinator_restart", 5.0, None, duration_s=10.0)])
    w.fleet_document["work"] = [*WORK, [-29.5, -51.1]]  # 60 km north: no vehicle can fly it
    _, s = fly(w, tmp_path)
    assert s["result"] == "not flown" and s["exit_code"] == 2, s
    assert s["stepped"]["simulated_s"] < 10.0, s["stepped"]
