"""A fleet campaign's worlds: drawn from the seed and the number alone, within the issue's ranges, each a fleet
file bt-exec fleet loads."""

from pathlib import Path

import pytest

from executive.campaign.fleet_world import BaseFleet, FleetWorld, draw_mission, draw_world, parse_fleet_rates
from executive.fleet.file import load_fleet
from executive.mission.geodesy import distance_m

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def base() -> BaseFleet:
    return BaseFleet.read(ROOT / "missions" / "fleet.yaml")


def test_the_same_world_for_the_same_seed_and_number(base, tmp_path):
    assert draw_world(3, 17, base) == draw_world(3, 17, base)
    assert draw_world(3, 17, base) != draw_world(3, 18, base) != draw_world(4, 17, base)
    world = draw_world(3, 17, base)
    world.write(tmp_path)
    import json
    assert FleetWorld.of_json(json.loads((tmp_path / "world.json").read_text())) == world


def test_worlds_within_the_ranges(base, tmp_path):
    kinds, works, classes = set(), set(), set()
    for n in range(1, 41):
        world, drawn = draw_mission(5, n, base)
        classes.update(c.split(":")[0] if ":" in c and c.split(":")[0] in ("dropout", "two_dropouts") else c
                       for c in drawn)
        names = [v["name"] for v in world.fleet_document["vehicles"]]
        assert 2 <= len(names) <= 8 and set(world.personalities) == set(names) == set(world.sim_faults)
        kinds.update(world.personalities.values())
        homes = list(world.homes().values())
        # Near each other, and apart by more than horizontal_m: they climb out together.
        gaps = [min(distance_m(a[0], a[1], b[0], b[1]) for b in homes if b is not a) for a in homes]
        assert all(15 < g < 100 for g in gaps), gaps
        fleet = load_fleet(world.write(tmp_path / str(n)))
        pois = fleet.work.load().pois
        works.add("survey" if isinstance(world.fleet_document["work"], dict) else "pois")
        if works == {"pois"} or not isinstance(world.fleet_document["work"], dict):
            assert 5 <= len(pois) <= 60
        for f in world.fleet_faults:
            assert f.kind in ("executive_killed", "api_silent", "coordinator_restart") and f.at_s > 0
            assert (f.vehicle is None) == (f.kind == "coordinator_restart")
    assert kinds == {"ardupilot", "px4"} and works == {"pois", "survey"}
    assert {"dropout", "two_dropouts", "coordinator_restart", "push_towards"} <= classes


def test_homes_where_the_fence_allows(tmp_path):
    """A mission with an exclusion zone over the base home's east: no home and no PoI in it."""
    from executive.mission.limits import takeoff_problem
    survey = (ROOT / "missions" / "survey.yaml").read_text()
    (tmp_path / "m.yaml").write_text(survey.replace("../trees/survey.yaml", str(ROOT / "trees" / "survey.yaml"))
                                     .replace("path.poi", str(ROOT / "missions/path.poi"))
        + "fence:\n  zones:\n    - exclusion: [[-30.0715, -51.1215], [-30.0725, -51.1215], [-30.0725, -51.1203], "
          "[-30.0715, -51.1203]]\n")
    (tmp_path / "f.yaml").write_text((ROOT / "missions" / "fleet.yaml").read_text().replace(
        "mission: survey.yaml", "mission: m.yaml").replace("path.poi", str(ROOT / "missions/path.poi")))
    base = BaseFleet.read(tmp_path / "f.yaml")
    assert base.fenced
    for n in range(1, 6):
        world = draw_world(1, n, base)
        for lat, lon, _ in world.homes().values():
            assert takeoff_problem((lat, lon), base.geofence, base.home[:2]) is None
        if isinstance(world.fleet_document["work"], list):
            for lat, lon in world.fleet_document["work"]:
                assert takeoff_problem((lat, lon), base.geofence, base.home[:2]) is None


def test_fleet_rates():
    vehicles, fleet = parse_fleet_rates("battery=0.5,dropout=1,coordinator_restart")
    assert fleet == {"dropout": 1.0, "coordinator_restart": 0.1} and [k.value for k in vehicles] == ["battery"]
    assert parse_fleet_rates("none") == ({}, {})
    for bad in ("wind", "dropout=2", "bogus"):
        with pytest.raises(ValueError):
            parse_fleet_rates(bad)
