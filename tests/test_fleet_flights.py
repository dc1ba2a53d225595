"""bt-exec fleet on the simulator: a survey over three vehicles with a drop-out, the coordinator killed and
attached again (a drop-out of PoIs too), the separation watch and landings in turn, and what never flies (bad
input, a vehicle no connection reaches)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SPEEDUP = "10"
HOME = [-30.0720, -51.1200, 70]


def write_fleet(folder: Path, vehicles: list[dict[str, Any]], **more: Any) -> Path:
    doc = {"name": "test fleet", "mission": str(ROOT / "missions" / "survey.yaml"), "vehicles": vehicles,
           "work": {"file": str(ROOT / "missions" / "path.poi"), "format": "float64"},
           "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10, **more}
    path = folder / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def three() -> list[dict[str, Any]]:
    return [{"name": n, "connection": f"udpin:127.0.0.1:{14560 + k}"} for k, n in
            enumerate(("alpha", "bravo", "charlie"))]


def fleet(*args: str, timeout: float = 150) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "executive.cli", "fleet", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def summary_of(done: subprocess.CompletedProcess[str]) -> dict[str, Any]:
    assert done.stdout.strip(), done.stderr[-3000:]
    found: dict[str, Any] = json.loads(done.stdout.strip().splitlines()[-1])
    return found


def events(folder: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (folder / "coordinator.jsonl").read_text().splitlines() if line]


def camera_triggers(flight_log: Path) -> list[list[float]]:
    """Each mission plan a vehicle flew, as the DO_SET_CAM_TRIGG_DIST distances in it (its flight log)."""
    plans, last = [], None
    for line in flight_log.read_text().splitlines():
        plan = (json.loads(line).get("blackboard") or {}).get("mission_plan")
        if plan and plan != last:
            plans.append([it["param1"] for it in plan["items"] if it["command"] == 206])
            last = plan
    return plans


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_survey_over_three_one_drops_out_its_band_flown_by_a_survivor_with_its_camera(tmp_path: Path) -> None:
    # missions/fleet-grid.yaml: the field survey in three bands; charlie's battery falls below its battery_low_pct
    # (the drop-out as a user writes it) and the rest of its band goes to a survivor as survey work. Timed from its
    # arming: at @100 a loaded CI machine's start-up (130 simulated seconds) had it drop out before take-off. At
    # +50: on its 50 m layer to its band, then down to the survey's 40 m over the band's first point (+35 was in
    # that descent, its band not begun).
    run = tmp_path / "run"
    done = fleet(str(ROOT / "missions" / "fleet-grid.yaml"), "--sim", "--speedup", SPEEDUP, "--sim-fault",
                 "charlie:battery_low@armed+50", "--out", str(run), "--json")
    s = summary_of(done)
    assert s["pois_total"] == s["pois_flown"] == 28, done.stderr[-3000:]
    assert [p["times_flown"] for p in s["pois"]] == [1] * 28
    assert [v["landed_at"] for v in s["vehicles"]] == ["home"] * 3, s["vehicles"]
    assert all(v["landed_from_home_m"] < 4 for v in s["vehicles"]), s["vehicles"]  # homes 8 m apart: each its own
    charlie = s["vehicles"][2]
    assert charlie["state"] == "dropped_out" and "battery_low" in charlie["reason"] and charlie["exit_code"] == 1
    assert 0 < charlie["pois_reached"] < charlie["pois_given"], charlie  # in the air, its band begun
    (r,) = s["reallocations"]
    assert r["dropped"] == "charlie" and r["left"] and all(x["accepted"] for x in r["sent"])
    assert sorted(i for x in r["sent"] for i in x["pois"]) == sorted(r["left"])
    for taken in r["sent"]:  # the band's rest in its own order, the camera on over it and off after it
        assert taken["pois"] == sorted(taken["pois"])
        plans = camera_triggers(run / f"{taken['vehicle']}.flight.jsonl")
        # Its own band first (a survivor still on the ground flies charlie's after it in its first plan).
        assert plans[0][:2] == [pytest.approx(12.0), 0.0] and len(plans[0]) in (2, 4), plans
        # Its own band's rest (the camera on still, if its first point was behind it), then charlie's as survey
        # work: the camera on at its first point and off at its last.
        assert plans[-1][:-2] in ([pytest.approx(12.0), 0.0], [0.0]), plans
        assert plans[-1][-2:] == [pytest.approx(12.0), 0.0], plans
    assert done.returncode == s["exit_code"] == 1  # a vehicle aborted (its battery), though all was covered
    kinds = [e["kind"] for e in events(run)]
    assert kinds[0] == "allocation" and "dropout" in kinds and "reallocation" in kinds and kinds[-1] == "summary"
    m = s["makespan"]
    assert m["planned_s"] and m["single_vehicle_s"] and m["flown_clock"] == "autopilot"
    assert m["flown_s"] > m["planned_s"] * 0.8  # the vehicles' own seconds (speed-up 10), not the wall's


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_the_coordinator_killed_the_vehicles_fly_on_and_attach_goes_on(tmp_path: Path) -> None:
    path = write_fleet(tmp_path, three())
    run = tmp_path / "run"
    coordinator = subprocess.Popen([sys.executable, "-m", "executive.cli", "fleet", str(path), "--sim", "--speedup",
                                    SPEEDUP, "--sim-fault", "3:battery:20@100", "--out", str(run)],
                                   cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline:
            if (run / "coordinator.jsonl").exists() and any(e["kind"] == "release" for e in events(run)):
                break
            time.sleep(0.2)
        else:
            pytest.fail("the fleet was never released")
        time.sleep(1.0)
    finally:
        coordinator.send_signal(signal.SIGKILL)
        coordinator.wait()
    record = json.loads((run / "executives.json").read_text())
    pids = [e["pid"] for e in record["executives"]]
    time.sleep(2.0)
    for pid in pids:  # no executive died with its coordinator
        os.kill(pid, 0)
    done = fleet(str(path), "--attach", str(run), "--json")
    s = summary_of(done)
    assert [p["times_flown"] for p in s["pois"]] == [1] * 10, done.stderr[-3000:]
    assert [v["landed_at"] for v in s["vehicles"]] == ["home"] * 3
    assert [e["kind"] for e in events(run)].count("attach") == 1
    assert s["vehicles"][2]["state"] == "dropped_out" and s["reallocations"]
    assert s["makespan"]["flown_s"] > 100  # in the flights' own seconds (speed-up 10), as the first one knew them


@pytest.mark.slow
@pytest.mark.timeout(90)
def test_the_coordinator_killed_for_good_a_vehicle_held_to_take_off_in_turn_goes_alone(tmp_path: Path) -> None:
    # Homes 3 m apart: bravo (the higher layer) takes off first, alpha waits on the ground for it. The coordinator
    # is killed then and never comes back. alpha's hold to take off in turn was a lease: unrenewed, it lapses,
    # and alpha flies its part and lands, as bravo does. Before leases, alpha waited for its start for ever.
    work = [{"lat": round(HOME[0] + 80 / 111_195.0, 7), "lon": HOME[1], "hold_s": 5},
            {"lat": round(HOME[0] - 80 / 111_195.0, 7), "lon": HOME[1], "hold_s": 5}]
    path = write_fleet(tmp_path, three()[:2], work=work)
    run = tmp_path / "run"
    coordinator = subprocess.Popen([sys.executable, "-m", "executive.cli", "fleet", str(path), "--sim",
                                    "--sim-spacing", "3", "--speedup", SPEEDUP, "--out", str(run)],
                                   cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pids: list[int] = []
    try:
        deadline = time.monotonic() + 45
        while time.monotonic() < deadline:
            if (run / "coordinator.jsonl").exists() and any(e["kind"] == "release" for e in events(run)):
                break
            time.sleep(0.2)
        else:
            pytest.fail("the fleet was never released")
        time.sleep(0.5)  # a renewal or two of alpha's hold
    finally:
        coordinator.send_signal(signal.SIGKILL)
        coordinator.wait()
    try:
        release = next(e for e in events(run) if e["kind"] == "release")
        assert "released 1 of 2 vehicles; alpha to take off in turn" in release["message"], release
        pids = [e["pid"] for e in json.loads((run / "executives.json").read_text())["executives"]]
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and any(_running(pid) for pid in pids):
            time.sleep(0.5)
        assert not any(_running(pid) for pid in pids), "an executive still runs: a vehicle never landed"
        for name in ("alpha", "bravo"):
            done = json.loads((run / f"{name}.out.json").read_text().strip().splitlines()[-1])
            assert done["exit_code"] == 0 and done["pois_done"] == [1], (name, done)
        lapsed = (run / "alpha.flight.jsonl").read_text()
        assert "the hold to take off in turn lapsed" in lapsed
        assert "the hold to take off in turn lapsed" not in (run / "bravo.flight.jsonl").read_text()
    finally:
        for pid in pids:  # what this test started, should it fail
            if _running(pid):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_the_coordinator_killed_for_good_while_it_holds_one_paused_that_one_resumes_and_lands(tmp_path: Path) -> None:
    # As the landings in turn flight below: alpha comes home on bravo's level while bravo hovers between the
    # homes, and the coordinator pauses alpha on its layer. The coordinator is killed then and never comes back.
    # The pause was a lease: unrenewed, alpha resumes by itself and lands. Before leases, alpha hovered there
    # until its pack called it home. (Under load the two may also meet on one level while bravo flies to the
    # field and alpha climbs 10 m away: bravo is held for separation first, and let go. CI, load 2 cores.)
    field = [{"lat": HOME[0], "lon": HOME[1], "alt": 40, "hold_s": 90},
             {"lat": HOME[0] + 150 / 111_195.0, "lon": HOME[1], "alt": 40}]
    vehicles = three()[:2]
    vehicles[0]["parameters"] = {"endurance_min": 2.5}
    path = write_fleet(tmp_path, vehicles, work=field)
    run = tmp_path / "run"
    coordinator = subprocess.Popen([sys.executable, "-m", "executive.cli", "fleet", str(path), "--sim",
                                    "--sim-spacing", "20", "--speedup", SPEEDUP, "--out", str(run)],
                                   cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    pids: list[int] = []
    try:
        deadline = time.monotonic() + 80
        while time.monotonic() < deadline:
            if (run / "coordinator.jsonl").exists() and any(_landing_pause(e) for e in events(run)):
                break
            time.sleep(0.1)
        else:
            seen = events(run) if (run / "coordinator.jsonl").exists() else None
            pytest.fail(f"alpha was never held to land after bravo: {seen}")
    finally:
        coordinator.send_signal(signal.SIGKILL)
        coordinator.wait()
    try:
        pause = next(e for e in events(run) if _landing_pause(e))
        assert pause["other"] == "bravo", pause
        pids = [e["pid"] for e in json.loads((run / "executives.json").read_text())["executives"]]
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and any(_running(pid) for pid in pids):
            time.sleep(0.5)
        assert not any(_running(pid) for pid in pids), "an executive still runs: a vehicle never landed"
        for name in ("alpha", "bravo"):
            done = json.loads((run / f"{name}.out.json").read_text().strip().splitlines()[-1])
            assert done["exit_code"] == 0 and done["pois_done"] == [1], (name, done)
        assert "the pause's lease ran out, not renewed: resuming the mission" in \
            (run / "alpha.flight.jsonl").read_text()
    finally:
        for pid in pids:  # what this test started, should it fail
            if _running(pid):
                os.kill(pid, signal.SIGKILL)


def _landing_pause(event: dict[str, Any]) -> bool:
    return event["kind"] == "pause" and event["vehicle"] == "alpha" and event["why"] == "landing"


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_two_on_one_level_are_held_apart_and_land_in_turn_where_a_way_home_crosses(tmp_path: Path) -> None:
    # Every PoI at 40 m: both vehicles fly there whatever their layers. bravo hovers 90 s over the field between
    # the two homes (10 m from each: homes 20 m apart, so that both take off at once; 8 m apart, alpha waited on
    # the ground for bravo, take-offs in turn, and no landing was left to take in turn); alpha (too short a pack
    # for that hold) flies the PoI 150 m north and comes home on bravo's level, its way home over bravo. Before
    # landings in turn, alpha came down 4 m from bravo at 0 m vertically. Now alpha holds on its layer until
    # bravo is down or clear of alpha's landing point.
    from executive.mission.geodesy import distance_m
    from tests.fleet_tracks import closest_on_one_level, samples
    field = [{"lat": HOME[0], "lon": HOME[1], "alt": 40, "hold_s": 90},
             {"lat": HOME[0] + 150 / 111_195.0, "lon": HOME[1], "alt": 40}]
    vehicles = three()[:2]
    vehicles[0]["parameters"] = {"endurance_min": 2.5}
    path = write_fleet(tmp_path, vehicles, work=field)
    run = tmp_path / "run"
    s = summary_of(fleet(str(path), "--sim", "--sim-spacing", "20", "--speedup", SPEEDUP, "--out", str(run),
                         "--json"))
    assert s["allocation"]["routes"] == {"alpha": [1], "bravo": [0]}, s["allocation"]
    # From the autopilots' own positions: while either flew its way home (its RTL item), never on one level
    # within horizontal_m. (Not the take-off: alpha may climb beside bravo hovering there, a limit of its own.)
    closest = closest_on_one_level(run, ["alpha", "bravo"], 5.0)
    assert closest is None or closest.horizontal_m >= 15, closest
    pauses = [e for e in events(run) if e["kind"] == "pause"]
    assert any(e["vehicle"] == "alpha" and e["other"] == "bravo" and e["why"] == "landing" for e in pauses), pauses
    assert [e["kind"] for e in events(run)].count("resume") == len(pauses) and s["separation"]["landing_waits"] >= 1
    alpha, bravo = s["vehicles"]
    assert alpha["landed_at"] == bravo["landed_at"] == "home"
    # alpha leaves its layer (its descent home begins) only with bravo down or beyond horizontal_m of alpha's
    # home, by the tlogs' times (one machine, one clock). Not "alpha down last": bravo's home is 20 m from alpha's,
    # outside 15 m, so both may come down at once, each over its own home (CI saw alpha down 2 s before bravo).
    alpha_track, bravo_track = (samples(run / f"{n}.tlog") for n in ("alpha", "bravo"))
    home = next((p.lat, p.lon) for p in alpha_track if p.lat or p.lon)  # before a fix, 0, 0
    way = [p for p in alpha_track if p.way_home and p.airborne]
    top = max(p.alt_rel_m for p in way)
    began = max(p.t for p in way if p.alt_rel_m >= top - 2.0)
    then = min(bravo_track, key=lambda p: abs(p.t - began))
    assert not then.airborne or distance_m(then.lat, then.lon, *home) >= 15, (then, began)
    assert s["pois_flown"] == 2 and s["exit_code"] == 0


def test_a_vehicle_named_twice_is_exit_2_and_nothing_starts(tmp_path: Path) -> None:
    path = write_fleet(tmp_path, [three()[0], dict(three()[1], name="alpha")])
    run = tmp_path / "run"
    done = fleet(str(path), "--sim", "--out", str(run), timeout=60)
    assert done.returncode == 2, done.stderr
    assert "alpha" in done.stderr and "fleet.yaml" in done.stderr
    assert not (run / "executives.json").exists()


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_no_vehicle_reachable_is_exit_3(tmp_path: Path) -> None:
    mission = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    mission.update(tree=str(ROOT / "trees" / "survey.yaml"), connection={"url": "udpin:127.0.0.1:1",
                                                                        "connect_timeout_s": 2},
                   pois={"file": str(ROOT / "missions" / "path.poi"), "format": "float64"})
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(mission))
    vehicles = [dict(v, home=HOME) for v in three()[:2]]
    path = write_fleet(tmp_path, vehicles, mission=str(tmp_path / "m.yaml"))
    done = fleet(str(path), "--out", str(tmp_path / "run"), timeout=100)
    assert done.returncode == 3, done.stderr[-2000:]
    assert "alpha could not be reached" in done.stderr and "nothing flew" in done.stderr


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_one_vehicle_unreachable_is_exit_2_and_the_other_never_flies(tmp_path: Path) -> None:
    from executive.sim.process import SimProcess
    mission = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    mission.update(tree=str(ROOT / "trees" / "survey.yaml"), connection={"url": "udpin:127.0.0.1:1",
                                                                        "connect_timeout_s": 3},
                   pois={"file": str(ROOT / "missions" / "path.poi"), "format": "float64"})
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(mission))
    sim = SimProcess(["--speedup", "10", "--gps-delay", "1"])
    try:
        vehicles = [{"name": "alpha", "connection": sim.url, "home": HOME},
                    {"name": "bravo", "connection": "udpin:127.0.0.1:14599", "home": HOME}]
        path = write_fleet(tmp_path, vehicles, mission=str(tmp_path / "m.yaml"))
        run = tmp_path / "run"
        done = fleet(str(path), "--out", str(run), timeout=100)
        assert done.returncode == 2, done.stderr[-2000:]
        assert "bravo could not be reached" in done.stderr
        deadline = time.monotonic() + 20
        alpha: dict[str, Any] = {}
        while time.monotonic() < deadline and not alpha:
            text = (run / "alpha.out.json").read_text().strip()
            alpha = json.loads(text.splitlines()[-1]) if text else {}
            time.sleep(0.2)
        assert alpha["route"] is None and alpha["pois_reached"] == 0  # held at its start: nothing planned or armed
        assert "SIGTERM" in alpha["reason"]
    finally:
        sim.stop()


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_homes_3_m_apart_take_off_in_turn_the_highest_layer_first(tmp_path: Path) -> None:
    # Three vehicles 3 m apart, one PoI each 80 m out with a hold. Released together, they climbed side by side
    # (the closest two while either took off, on one level: 3.0 m at 0.05 m vertically at speed-up 2, 4.2 m at
    # 3.5 m at 10). Now charlie (50 m) goes first, bravo (45 m) once charlie is on its layer and away, then alpha;
    # and one waits on the ground while a neighbour comes home to land beside it.
    from tests.fleet_tracks import closest_on_one_level
    out = [(60, 60), (90, 60), (120, 60)]  # holds long enough that none comes home while another takes off
    work = [{"lat": round(HOME[0] + 80 * math.cos(math.radians(b)) / 111_195.0, 7),
             "lon": round(HOME[1] + 80 * math.sin(math.radians(b)) / (111_195.0 * math.cos(math.radians(HOME[0]))),
                          7), "hold_s": hold} for b, hold in out]
    path = write_fleet(tmp_path, three(), work=work)
    run = tmp_path / "run"
    s = summary_of(fleet(str(path), "--sim", "--sim-spacing", "3", "--speedup", SPEEDUP, "--out", str(run), "--json"))
    assert s["pois_flown"] == 3 and s["exit_code"] == 0, s
    names = ["alpha", "bravo", "charlie"]
    layers = {n: float(yaml.safe_load((run / f"{n}.mission.yaml").read_text())["parameters"]["altitude_m"])
              for n in names}
    assert layers == {"alpha": 40.0, "bravo": 45.0, "charlie": 50.0}
    closest = closest_on_one_level(run, names, 5.0, take_off=layers)
    print(f"closest on one level while either took off: {closest}")
    assert closest is None or closest.horizontal_m >= 15, closest
    log = events(run)
    release = next(e for e in log if e["kind"] == "release")
    assert "released 1 of 3 vehicles; bravo, alpha to take off in turn" in release["message"]
    went = [e for e in log if e["kind"] == "takeoff"]
    assert [e["vehicle"] for e in went] == ["bravo", "alpha"]
    assert went[0]["waited_for"] == ["charlie"] and went[1]["waited_for"][:2] == ["charlie", "bravo"]
    assert all(e["waited_s"] > 0 for e in went)
    assert not [e for e in log if e["kind"] == "takeoff_skip"], log  # nobody waited out the limit


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_drop_out_at_the_release_is_re_planned_at_once_over_the_vehicles_on_the_ground(tmp_path: Path) -> None:
    # Homes 3 m apart: charlie takes off first, bravo and alpha wait on the ground for their turn. charlie's pack
    # shows 20 % from its boot: released, its BatteryLow takes charge and its run ends before it flies. Its PoIs go
    # at once to the two on the ground, whose ChangeOnGround takes them with the full pack (before, the coordinator
    # waited up to 120 s for them to take off).
    path = write_fleet(tmp_path, three())
    run = tmp_path / "run"
    done = fleet(str(path), "--sim", "--sim-spacing", "3", "--speedup", SPEEDUP, "--sim-fault", "charlie:battery:20@0",
                 "--out", str(run), "--json")
    s = summary_of(done)
    assert [p["times_flown"] for p in s["pois"]] == [1] * 10 and s["pois_flown"] == 10, done.stderr[-3000:]
    assert [(v["name"], v["state"]) for v in s["vehicles"]] == [
        ("alpha", "completed"), ("bravo", "completed"), ("charlie", "dropped_out")], s["vehicles"]
    assert "battery_low" in s["vehicles"][2]["reason"]
    (r,) = s["reallocations"]
    # One still without a position (its GPS not yet used) refuses for the moment and is asked again 2 s later.
    accepted = [x for x in r["sent"] if x["accepted"]]
    assert all("is not being flown now" in x["reason"] for x in r["sent"] if not x["accepted"]), r
    assert r["dropped"] == "charlie" and sorted(i for x in accepted for i in x["pois"]) == sorted(r["left"]), r
    assert len(r["left"]) == 5
    log = events(run)
    at = {e["kind"]: e["time"] for e in reversed(log)}  # the first of each kind
    assert at["reallocation"] - at["dropout"] < 10, log  # re-planned at once, none waited for (up to 120 s before)
    # Taken on the ground (its ChangeOnGround's record says so) by one still waiting for its turn then: alpha. bravo,
    # released at charlie's drop-out, refuses while it arms ("not being flown now") and may take its part in the air.
    released = {e["vehicle"]: e["time"] for e in reversed(log) if e["kind"] == "takeoff"}
    assert released["alpha"] > at["reallocation"], log
    waiting = [x for x in accepted if released[x["vehicle"]] > at["reallocation"]]
    assert waiting, r
    for taken in accepted:
        own = json.loads((run / f"{taken['vehicle']}.out.json").read_text().strip().splitlines()[-1])
        on_ground = [h["why"].endswith("(on the ground)") for h in own["changes"]["history"]]
        assert on_ground and (all(on_ground) or taken not in waiting), own["changes"]
        assert len(own["changes"]["added"]) == sum(len(x["pois"]) for x in accepted if x["vehicle"] == taken["vehicle"])
