"""`check`, `plan` and `render` take a fleet file as they take a mission file."""

import json

import pytest

from executive.cli.main import main
from tests.conftest import ROOT
from tests.executive.fleet.test_fleet_file import VEHICLES, fleet_file

pytest.importorskip("ortools")
FLEET = str(ROOT / "missions" / "fleet.yaml")


def test_check_a_fleet_file(capsys):
    assert main(["check", FLEET, str(ROOT / "missions" / "survey.yaml")]) == 0
    out = capsys.readouterr().out
    assert "fleet.yaml: ok (fleet of 3 vehicles, 10 PoIs)" in out and "survey.yaml: ok (mission)" in out
    assert "against" in out and "for alpha alone" in out


def test_plan_prints_each_vehicles_route_and_the_makespan_against_one_vehicle(capsys):
    assert main(["plan", FLEET]) == 0
    out = capsys.readouterr().out
    for name, altitude in (("alpha", 40), ("bravo", 45), ("charlie", 50)):
        assert f"  {name}: from " in out and f"at {altitude} m" in out
    assert "makespan: about" in out and "for alpha alone" in out
    assert main(["plan", FLEET, "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    flown = sorted(n for v in got["vehicles"] for n in v["pois"])
    assert flown == list(range(1, 11)) and not got["uncovered"]
    assert got["makespan_s"] == max(v["estimate_s"] for v in got["vehicles"])
    assert got["single_vehicle_s"] > got["makespan_s"]


def test_a_bad_fleet_file_is_exit_2_at_its_line(tmp_path, capsys):
    path = fleet_file(tmp_path, VEHICLES.replace("name: bravo", "name: alpha"))
    for command in ("check", "plan"):
        assert main([command, str(path)]) == 2
        assert "fleet.yaml:8: vehicle 'alpha' is named twice" in capsys.readouterr().err


def test_a_poi_no_vehicle_reaches_is_exit_2_naming_it_and_the_nearest_shortfall(tmp_path, capsys):
    path = fleet_file(tmp_path)
    text = path.read_text().replace("work:\n  file: path.poi\n  format: float64\n",
                                    "work:\n  - [-30.0724, -51.1194]\n  - [-30.0300, -51.1194]\n")
    path.write_text(text)
    mission = tmp_path / "survey.yaml"  # 4.7 km away: not beyond the limits, beyond the packs
    mission.write_text(mission.read_text().replace("max_distance_m: 800", "max_distance_m: 0"))
    for command in ("check", "plan"):
        assert main([command, str(path)]) == 2
        err = capsys.readouterr().err
        assert "PoI 2 (" in err and "no vehicle can fly it within its pack" in err and "the nearest, " in err


def test_vehicles_without_a_home_plan_from_home_option(tmp_path, capsys):
    path = fleet_file(tmp_path, VEHICLES.replace("    home: [-30.0720, -51.1200, 70]\n", ""))
    assert main(["plan", str(path), "--home=-30.0721,-51.1201", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    homes = [v["home"] for v in got["vehicles"]]
    assert homes[0][:2] == [-30.0721, -51.1201] and homes[1][0] == pytest.approx(-30.0721)
    assert homes[0] != homes[1]  # a few metres apart
    assert main(["plan", str(path), "--json"]) == 0  # the first PoI, said
    assert "planned from PoI 1" in " ".join(json.loads(capsys.readouterr().out)["notes"])


def test_render_draws_one_diagram_per_vehicle(tmp_path, capsys):
    pytest.importorskip("graphviz")
    out = tmp_path / "fleet.dot"
    assert main(["render", FLEET, "-o", str(out)]) == 0, capsys.readouterr().err
    for name in ("alpha", "bravo", "charlie"):
        assert (tmp_path / f"fleet-{name}.dot").read_text().strip()
    assert "50" in (tmp_path / "fleet-charlie.dot").read_text()


def test_without_ortools_check_says_the_file_is_good_and_plan_says_what_to_install(monkeypatch, capsys):
    import sys
    monkeypatch.setitem(sys.modules, "ortools", None)
    monkeypatch.setitem(sys.modules, "ortools.constraint_solver", None)
    assert main(["check", FLEET]) == 0
    assert "ok (fleet of 3 vehicles); note: its work is not allocated" in capsys.readouterr().out
    assert main(["plan", FLEET]) == 2
    assert "bt-exec[fleet]" in capsys.readouterr().err


def test_homes_closer_than_horizontal_m_are_noted_they_land_in_turn(tmp_path, capsys):
    path = fleet_file(tmp_path, VEHICLES.replace("    home: [-30.0720, -51.1200, 70]\n", ""))
    assert main(["plan", str(path), "--home=-30.0721,-51.1201", "--json"]) == 0  # homes 3 m apart
    notes = " ".join(json.loads(capsys.readouterr().out)["notes"])
    assert "homes closer than horizontal_m" in notes and "3 m apart; those take off in turn" in notes, notes


def test_layers_lifted_over_the_works_own_level_are_noted(tmp_path, capsys):
    assert main(["plan", str(ROOT / "missions" / "fleet-grid.yaml"), "--json"]) == 0  # survey at 40 m
    got = json.loads(capsys.readouterr().out)
    notes = " ".join(got["notes"])
    assert "the layers are lifted over the work's own level (40 m): vehicle k transits at 45 + k x 5 m" in notes
    assert [v["altitude_m"] for v in got["vehicles"]] == [45, 50, 55], got["vehicles"]
    assert main(["plan", FLEET, "--json"]) == 0  # PoIs of no altitude of their own: each flown on its layer
    assert "the work's own level" not in " ".join(json.loads(capsys.readouterr().out)["notes"])
    # A vehicle's own altitude_m is its layer, on the work's level or not: that is said.
    text = (ROOT / "missions" / "fleet-grid.yaml").read_text().replace(
        "    sysid: 1\n", "    sysid: 1\n    parameters: {altitude_m: 40}\n", 1).replace(
        "mission: grid.yaml", f"mission: {ROOT / 'missions' / 'grid.yaml'}").replace(
        "file: field.kml", f"file: {ROOT / 'missions' / 'field.kml'}")
    (tmp_path / "fleet.yaml").write_text(text)
    assert main(["plan", str(tmp_path / "fleet.yaml"), "--json"]) == 0
    notes = " ".join(json.loads(capsys.readouterr().out)["notes"])
    assert "alpha's layer, its own altitude_m (40 m), is the work's own level (40 m)" in notes, notes


def test_a_poi_beyond_max_distance_m_is_refused_by_the_allocation_at_its_line(tmp_path, capsys):
    path = fleet_file(tmp_path)
    text = path.read_text().replace("work:\n  file: path.poi\n  format: float64\n",
                                    "work:\n  - [-30.0724, -51.1194]\n  - [-30.0720, -51.1100]\n")
    path.write_text(text)
    for command in ("check", "plan"):
        assert main([command, str(path)]) == 2
        err = capsys.readouterr().err
        assert f"PoI 2 ({path}:14:5): no vehicle's limits allow it; the nearest, " in err, err
        assert "beyond max_distance_m 800 m" in err
        assert "alpha (" not in err and "bravo (" not in err  # the allocation said it, not a vehicle's own plan


def test_a_vehicles_own_max_distance_m_keeps_it_near_and_the_others_fly_the_rest(tmp_path, capsys):
    from executive.mission.geodesy import distance_m
    path = fleet_file(tmp_path, VEHICLES.replace("battery_reserve_pct: 30}", "battery_reserve_pct: 30, "
                                                                          "max_distance_m: 250}"))
    assert main(["plan", str(path), "--json"]) == 0, capsys.readouterr().err
    got = json.loads(capsys.readouterr().out)
    bravo = got["vehicles"][1]
    home = bravo["home"]
    from executive.mission.files import FileFormat, read_mission_file
    pois = read_mission_file(ROOT / "missions" / "path.poi", FileFormat("float64")).pois
    assert bravo["pois"] and all(distance_m(home[0], home[1], pois[n - 1].lat, pois[n - 1].lon) <= 250
                                 for n in bravo["pois"])
    assert sorted(n for v in got["vehicles"] for n in v["pois"]) == list(range(1, 11))
