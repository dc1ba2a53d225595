"""``bt-exec fleet`` on the real autopilots (issue 33): three ArduCopter SITL (``-I 0/1/2``, SYSID_THISMAV 1/2/3,
default settings) split six of the survey's PoIs, one of them has its battery forced low in flight through its own
second port and the others fly what it left; and a mixed fleet, two ArduCopter SITL and a PX4 SITL, flies them
to the end. Every PoI is flown exactly once and each vehicle lands at its own home, by the fleet's --json summary.

CI time: six PoIs within 260 m of home (not the survey's ten, out to 420 m), ArduCopter at its harness speed-up
(10), the mixed fleet at 5 (PX4 dropped uploads at 10 with other SITLs beside it, executive.sitl tests); the
drop-out flown in the three-ArduCopter flight rather than in a flight of its own."""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from executive.sitl.fleet import start_fleet, stop_fleet
from executive.sitl.ground_station import GroundStation
from tests.conftest import ROOT
from tests.fleet_tracks import closest_on_one_level
from tests.sitl.conftest import ARDUCOPTER, HOME, NO_ARDUCOPTER, NO_PX4, PX4_DIR, PX4_LAUNCHER, SITL_DIR, SPEEDUP

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not ARDUCOPTER.exists(), reason=NO_ARDUCOPTER)]

NAMES = ("alpha", "bravo", "charlie")
# The survey's first leg's three nearest PoIs and the second leg's (missions/path.poi 1-3 and 8-10): 62 to 261 m
# from home, two for each vehicle.
SURVEY_POIS = (0, 1, 2, 7, 8, 9)
MIXED_SPEEDUP = SPEEDUP / 2
# The mixed fleet's PoIs, under every layer (40, 45 and 50 m): each vehicle flies its legs on its layer and comes
# down to each PoI over it (BuildMission's transit_layer, set by the fleet), then climbs back. (The three
# ArduCopter's PoIs have none: the vertical legs make the allocation give alpha, the last to take off, 4 of the 6,
# and the others were home when it dropped out.)
POI_ALT_M = 35.0
LAYER_HELD_M = 2.5  # PX4 SIH held its 50 m layer at 49.0-51.6 m
OVER_M = 8.0  # a vehicle this close to a PoI or its home may be off its layer: its descent, climb, take-off, landing


def survey_pois() -> list[list[float]]:
    raw = (ROOT / "missions" / "path.poi").read_bytes()
    return [list(struct.unpack_from("<dd", raw, 16 * i)) for i in SURVEY_POIS]


def write_fleet(folder: Path, vehicles: list[Any], poi_alt: float | None = None) -> Path:
    """A fleet file over the survey mission: each vehicle its SITL's URL, its system id and its SITL's home;
    ``poi_alt``: every PoI's own altitude (None: each flown on its vehicle's layer)."""
    doc = {"name": "SITL fleet", "mission": str(ROOT / "missions" / "survey.yaml"),
           "vehicles": [{"name": name, "connection": v.url, "autopilot": "px4" if v.kind == "px4" else "ardupilot",
                         "sysid": v.sysid, "home": [v.home[0], v.home[1], v.home[2]]}
                        for name, v in zip(NAMES, vehicles)],
           "work": [{"lat": lat, "lon": lon, **({} if poi_alt is None else {"alt": poi_alt})}
                    for lat, lon in survey_pois()],
           "allocation": {"objective": "makespan", "time_limit_s": 1},
           "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10}
    path = folder / "fleet.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def start_coordinator(path: Path, run: Path) -> subprocess.Popen[str]:
    # --ready-timeout: beyond the default 50 s, for a loaded machine (seen with load 16 on 2 cores: a PX4's
    # executive lost its heartbeats for half a minute before it found its autopilot ready)
    return subprocess.Popen([sys.executable, "-m", "executive.cli", "fleet", str(path), "--out", str(run), "--json",
                             "--ready-timeout", "120"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finished(proc: subprocess.Popen[str], timeout: float) -> tuple[int, dict[str, Any], str]:
    out, err = proc.communicate(timeout=timeout)
    assert out.strip(), f"no summary (exit {proc.returncode}):\n{err[-4000:]}"
    return proc.returncode, json.loads(out.strip().splitlines()[-1]), err


def events(run: Path) -> list[dict[str, Any]]:
    path = run / "coordinator.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines() if line] if path.exists() else []


def state(run: Path) -> dict[str, Any]:
    try:
        found: dict[str, Any] = json.loads((run / "coordinator.json").read_text())
        return found
    except (OSError, ValueError):  # not written yet, or being replaced
        return {}


def wait_for(cond: Any, timeout: float, proc: subprocess.Popen[str], what: str) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        found = cond()
        if found:
            return found
        if proc.poll() is not None:
            pytest.fail(f"the coordinator ended (exit {proc.returncode}) before {what}:\n{proc.stderr.read()[-4000:]}"
                        if proc.stderr else f"the coordinator ended before {what}")
        time.sleep(0.2)
    pytest.fail(f"no {what} within {timeout:.0f} s")


def check_apart_on_the_way_home(run: Path, unheld: dict[str, float] | None = None) -> None:
    """From the autopilots' own tlogs: while any flew its way home (its RTL item, or RTL / LAND), no two were
    within horizontal_m (15) on one level (layer_m 5): held on their layers, landed in turn. Before landings in
    turn, a mixed-fleet run saw 3.4 m horizontally and 0.5 m vertically there. ``unheld``: a drop-out's emergency
    return from its drop-out on, which the coordinator never holds (docs/fleet.md, Keeping apart: its known gap),
    counts for no pair; the closest with it is printed."""
    closest = closest_on_one_level(run, list(NAMES), 5.0, unheld=unheld)
    print(f"closest on one level on the way home: {closest}")
    if unheld:
        print(f"... with the emergency's return: {closest_on_one_level(run, list(NAMES), 5.0)}")
    assert closest is None or closest.horizontal_m >= 15, closest


def check_apart_taking_off(run: Path, unheld: dict[str, float] | None = None) -> None:
    """From the autopilots' own tlogs: while any climbed to its layer, no two were within horizontal_m (15) on
    one level (layer_m 5): homes 8 m apart, they took off in turn, the highest layer first. ``unheld``: as for
    :func:`check_apart_on_the_way_home`."""
    layers = {n: float(yaml.safe_load((run / f"{n}.mission.yaml").read_text())["parameters"]["altitude_m"])
              for n in NAMES}
    closest = closest_on_one_level(run, list(NAMES), 5.0, take_off=layers, unheld=unheld)
    print(f"closest on one level while taking off: {closest}")
    assert closest is None or closest.horizontal_m >= 15, closest
    went = [e["vehicle"] for e in events(run) if e["kind"] == "takeoff"]
    assert went == ["bravo", "alpha"], went  # charlie (50 m) released first, then bravo (45 m), then alpha


def check_on_layers_between_pois(run: Path) -> None:
    """From the autopilots' own tlogs: airborne and more than OVER_M from every PoI and from its home, each vehicle
    was on its layer (within LAYER_HELD_M): it left its layer only over the work, at its take-off and landing."""
    from executive.mission.geodesy import distance_m
    from tests.fleet_tracks import samples
    pois = survey_pois()
    for name in NAMES:
        layer = float(yaml.safe_load((run / f"{name}.mission.yaml").read_text())["parameters"]["altitude_m"])
        track = [s for s in samples(run / f"{name}.tlog") if s.lat or s.lon]
        home = (track[0].lat, track[0].lon)
        away = [s for s in track if s.airborne and all(distance_m(s.lat, s.lon, *p) > OVER_M for p in [*pois, home])]
        off = [s for s in away if abs(s.alt_rel_m - layer) > LAYER_HELD_M]
        print(f"{name}: {len(away)} fixes away from the work and home, {len(off)} off its {layer:g} m layer")
        assert away and not off, (name, layer, off[:5])
        low = [s for s in track if s.airborne and any(distance_m(s.lat, s.lon, *p) < 2.5 for p in pois)]
        assert low and min(s.alt_rel_m for s in low) < POI_ALT_M + 1.0, (name, "never down at a PoI")


def check_every_poi_once_each_home(s: dict[str, Any], landed: list[str]) -> None:
    assert s["pois_total"] == len(SURVEY_POIS) and s["pois_flown"] == len(SURVEY_POIS), s["pois_uncovered"]
    assert [p["times_flown"] for p in s["pois"]] == [1] * len(SURVEY_POIS), s["pois"]
    given = {name: route for name, route in s["allocation"]["routes"].items() if route}
    assert sorted(given) == list(NAMES), f"the PoIs were not split over all three: {given}"
    by_name = {v["name"]: v for v in s["vehicles"]}
    for name in landed:  # homes 8 m apart: each at its own
        v = by_name[name]
        assert v["landed_at"] == "home" and v["landed_from_home_m"] < 4, v


@pytest.fixture
def sitl_fleet(tmp_path):
    started: list[Any] = []

    def make(kinds: list[str], speedup: float) -> list[Any]:
        vehicles = start_fleet(tmp_path / "sitl", kinds, HOME, speedup, arducopter_folder=SITL_DIR,
                               px4_folder=PX4_DIR)
        started.extend(vehicles)
        return vehicles

    yield make
    stop_fleet(started)


@pytest.mark.timeout(420)
def test_three_arducopters_split_the_survey_one_drops_out_the_others_fly_its_pois(sitl_fleet, tmp_path):
    """The PoIs split over all three; at its first PoI the vehicle given the most has its pack made to read 20 %
    (BATT_CAPACITY on its SERIAL1): its executive's battery_low brings it home, its PoIs not reached go to the
    others, and every PoI is flown once. Exit 1: a vehicle aborted, though everything was covered."""
    vehicles = sitl_fleet(["arducopter"] * 3, SPEEDUP)
    assert [(v.instance, v.sysid) for v in vehicles] == [(0, 1), (1, 2), (2, 3)]
    run = tmp_path / "run"
    proc = start_coordinator(write_fleet(tmp_path, vehicles), run)
    gcs = None
    try:
        plan = wait_for(lambda: next((e for e in events(run) if e["kind"] == "allocation"), None), 60, proc,
                        "allocation")
        victim = max(NAMES, key=lambda n: (len(plan["routes"][n]), -NAMES.index(n)))
        assert len(plan["routes"][victim]) >= 2, plan["routes"]
        sitl = vehicles[NAMES.index(victim)]
        wait_for(lambda: any(e["kind"] == "release" for e in events(run)), 150, proc, "release")
        gcs = GroundStation(sitl.gcs_url)
        assert gcs.target == (sitl.sysid, 1)
        capacity = gcs.get_param("BATT_CAPACITY")
        wait_for(lambda: next((t["reached"] for t in state(run).get("tracks", ()) if t["name"] == victim), None),
                 180, proc, f"{victim}'s first PoI")
        forced = gcs.force_battery_low(20)
        assert capacity and forced["BATT_CAPACITY"] < capacity
        wait_for(lambda: any(e["kind"] == "dropout" for e in events(run)), 60, proc, "drop-out")
        gcs.set_param("BATT_CAPACITY", capacity)  # the way home would drain the shrunk pack past critical too
        code, s, err = finished(proc, 240)
    finally:
        if gcs is not None:
            gcs.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    survivors = [n for n in NAMES if n != victim]
    check_every_poi_once_each_home(s, survivors)
    v = next(v for v in s["vehicles"] if v["name"] == victim)
    assert v["state"] == "dropped_out" and "battery_low" in v["reason"] and v["exit_code"] == 1, v
    assert 1 <= v["pois_reached"] < v["pois_given"], v
    (r,) = s["reallocations"]
    assert r["dropped"] == victim and r["left"], r
    # A survivor may refuse (seen: its last PoI reached between the plan and the send, its mission then past
    # taking more): the coordinator plans again over the rest. What was accepted is exactly what was left.
    taken = [x for x in r["sent"] if x["accepted"]]
    assert taken and {x["vehicle"] for x in r["sent"]} <= set(survivors), r
    assert sorted(i for x in taken for i in x["pois"]) == sorted(r["left"]), r
    assert all(x["reason"] for x in r["sent"] if not x["accepted"]), r
    flown_by = {p["n"] - 1: p["flown_by"] for p in s["pois"]}
    assert all(flown_by[i] in survivors for i in r["left"]), (r["left"], flown_by)
    for name in survivors:
        assert next(x for x in s["vehicles"] if x["name"] == name)["exit_code"] == 0
    # The flown makespan in the SITLs' own seconds (their time_boot_ms), as the planned one: at speed-up 10 the
    # wall's seconds are about a tenth of them.
    m = s["makespan"]
    assert m["flown_clock"] == "autopilot" and m["flown_s"] > 0.8 * m["planned_s"], m
    assert code == s["exit_code"] == 1, err[-4000:]
    # The victim's battery_low return is never held: a neighbour taking off 8 m from its home as it came down
    # beside it was 8.1 m away at 1.05 m (rehearsal 20: charlie home as bravo climbed out). Its tlog from its
    # drop-out on is left out; the survivors' ways home and take-offs are held to horizontal_m.
    dropped = next(e for e in events(run) if e["kind"] == "dropout")
    unheld = {victim: float(dropped["time"])}
    check_apart_on_the_way_home(run, unheld)
    check_apart_taking_off(run, unheld)


@pytest.mark.timeout(420)
@pytest.mark.skipif(not PX4_LAUNCHER.exists(), reason=NO_PX4)
def test_two_arducopters_and_a_px4_split_the_survey_and_each_lands_home(sitl_fleet, tmp_path):
    vehicles = sitl_fleet(["arducopter", "arducopter", "px4"], MIXED_SPEEDUP)
    assert [v.kind for v in vehicles] == ["arducopter", "arducopter", "px4"]
    assert len({v.sysid for v in vehicles}) == 3
    run = tmp_path / "run"
    proc = start_coordinator(write_fleet(tmp_path, vehicles, POI_ALT_M), run)
    try:
        code, s, err = finished(proc, 360)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    check_every_poi_once_each_home(s, list(NAMES))
    assert [v["exit_code"] for v in s["vehicles"]] == [0, 0, 0], s["vehicles"]
    assert s["reallocations"] == []
    assert code == s["exit_code"] == 0, err[-4000:]
    check_apart_on_the_way_home(run)
    check_apart_taking_off(run)
    check_on_layers_between_pois(run)
