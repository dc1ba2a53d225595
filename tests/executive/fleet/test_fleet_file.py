"""The fleet file: checked whole with file:line like a mission file, and each vehicle's own mission file from it."""

import dataclasses
import shutil
import textwrap

import pytest
import yaml

from behaviours import leaf_registry
from executive.cli.main import main
from executive.fleet.file import is_fleet_file, load_fleet
from executive.flight.mission_file import load_mission
from executive.mission.types import Poi
from executive.schema.yaml_source import Problems
from tests.conftest import ROOT

VEHICLES = """\
  - name: alpha
    connection: udpin:0.0.0.0:14551
    sysid: 1
    home: [-30.0720, -51.1200, 70]
  - name: bravo
    connection: udpin:0.0.0.0:14552
    sysid: 2
    parameters: {endurance_min: 12, battery_reserve_pct: 30}
"""


def fleet_file(tmp_path, vehicles=VEHICLES, extra="", mission_params=None):
    """A fleet file over a copy of the flagship survey (its tree, PoI file and parameters)."""
    shutil.copy(ROOT / "missions" / "path.poi", tmp_path / "path.poi")
    mission = (ROOT / "missions" / "survey.yaml").read_text().replace("../trees/", str(ROOT / "trees") + "/")
    if mission_params:
        mission = mission.replace("parameters:\n", "parameters:\n" + mission_params)
    (tmp_path / "survey.yaml").write_text(mission)
    path = tmp_path / "fleet.yaml"
    path.write_text(f"name: test fleet\nmission: survey.yaml\nvehicles:\n{vehicles}"
                    f"work:\n  file: path.poi\n  format: float64\n{textwrap.dedent(extra)}")
    return path


def problems(path):
    with pytest.raises(Problems) as info:
        load_fleet(path, leaf_registry())
    return [str(e) for e in info.value.errors]


def test_the_shipped_fleet_file_loads():
    fleet = load_fleet(ROOT / "missions" / "fleet.yaml", leaf_registry())
    assert [v.name for v in fleet.vehicles] == ["alpha", "bravo", "charlie"]
    assert fleet.objective == "makespan" and fleet.layer_m == 5 and fleet.horizontal_m == 15
    assert len(fleet.work.read()) == 10


def test_vehicles_get_their_layer_and_their_own_parameters(tmp_path):
    fleet = load_fleet(fleet_file(tmp_path, extra="separation: {layer_m: 7}\n"), leaf_registry())
    alpha, bravo = fleet.vehicles
    assert alpha.parameters["altitude_m"] == 40 and bravo.parameters["altitude_m"] == 47
    # Each autopilot's RTL climbs to the vehicle's own layer: two returning at once are not on one level.
    assert alpha.parameters["return_altitude_m"] == 40 and bravo.parameters["return_altitude_m"] == 47
    # And every leg of the mission on that layer, down to a PoI's own altitude only over it (BuildMission).
    assert alpha.parameters["transit_layer"] is bravo.parameters["transit_layer"] is True
    assert alpha.parameters["endurance_min"] == 15 and bravo.parameters["endurance_min"] == 12
    route = bravo.route_parameters()
    assert (route.altitude_m, route.endurance_min, route.battery_reserve_pct) == (47, 12, 30)
    assert alpha.home == (-30.072, -51.12, 70.0) and bravo.home is None
    assert (alpha.index, bravo.index) == (0, 1) and alpha.where.endswith("fleet.yaml:4")
    assert bravo.connection == "udpin:0.0.0.0:14552" and bravo.api is None


@pytest.mark.parametrize("vehicles, extra, line, words", [
    (VEHICLES.replace("name: bravo", "name: alpha"), "", 8, ["'alpha' is named twice", "first at"]),
    (VEHICLES.replace("14552", "14551").replace("sysid: 2", "sysid: 1"), "", 8,
     ["one system id, 1, on one connection udpin:0.0.0.0:14551"]),
    (VEHICLES.replace("14552", "14551").replace("    sysid: 2\n", ""), "", 8, ["each needs its own sysid"]),
    (VEHICLES.replace("    connection: udpin:0.0.0.0:14552\n", ""), "", 8, ["exactly one of connection", "neither"]),
    (VEHICLES.replace("    sysid: 2\n", "    api: http://10.0.0.2:8470\n"), "", 8, ["exactly one", "both"]),
    (VEHICLES.replace("sysid: 2", "sysd: 2"), "", 10, ["unknown key 'sysd'", "sysid", "connection", "tree"]),
    (VEHICLES.replace("endurance_min: 12", "endurance_mins: 12"), "", 11,
     ["parameter 'endurance_mins' is not declared by tree survey.yaml", "endurance_min"]),
    (VEHICLES.replace("endurance_min: 12", "endurance_min: 0"), "", 11, ["endurance_min"]),
    (VEHICLES, "separation: {layer_m: 90}\n", 8, ["layer is 130 m", "above its max_altitude_m 120"]),
    (VEHICLES.replace("sysid: 2", "sysid: 300"), "", 10, ["sysid", "255"]),
    (VEHICLES.replace("connection: udpin:0.0.0.0:14552", "connection: udpn:0.0.0.0:14552"), "", 9,
     ["connection"]),
    (VEHICLES, "allocation: {objective: fastest}\n", 15, ["objective", "makespan", "distance"]),
    (VEHICLES, "colour: red\n", 15, ["unknown key 'colour'", "vehicles", "separation"]),
    (VEHICLES.replace("[-30.0720, -51.1200, 70]", "[-130.0720, -51.1200]"), "", 7, ["home", "latitude"]),
])
def test_bad_fleet_files_say_where_and_what(tmp_path, vehicles, extra, line, words):
    path = fleet_file(tmp_path, vehicles, extra)
    errors = problems(path)
    assert any(f"fleet.yaml:{line}" in e and all(w in e for w in words) for e in errors), errors


def test_a_vehicle_may_say_its_own_altitude_but_not_inside_anothers_layer(tmp_path):
    vehicles = VEHICLES.replace("endurance_min: 12", "altitude_m: 60")
    fleet = load_fleet(fleet_file(tmp_path, vehicles), leaf_registry())
    assert [v.parameters["altitude_m"] for v in fleet.vehicles] == [40, 60]
    assert [v.parameters["return_altitude_m"] for v in fleet.vehicles] == [40, 60]
    own = load_fleet(fleet_file(tmp_path, VEHICLES.replace("endurance_min: 12", "return_altitude_m: 80")),
                     leaf_registry())
    assert [v.parameters["return_altitude_m"] for v in own.vehicles] == [40, 80]  # a vehicle's own is kept
    errors = problems(fleet_file(tmp_path, VEHICLES.replace("endurance_min: 12", "altitude_m: 42")))
    assert any("fleet.yaml:8" in e and "bravo transits at 42 m and alpha at 40 m" in e and "layer_m 5" in e
               for e in errors), errors


def _with_work(path, work):
    text = path.read_text().replace("work:\n  file: path.poi\n  format: float64\n", work)
    path.write_text(text)
    return path


@pytest.mark.parametrize("work, layers", [
    # A survey at the mission's own altitude: alpha's layer would be its level, crossing bravo's band there.
    ("work:\n  survey:\n    area: [[-30.0725, -51.1195], [-30.0725, -51.1185], [-30.0732, -51.1185]]\n"
     "    altitude_m: 40\n    spacing_m: 20\n    photos: none\n", [45, 50]),
    # PoIs of their own altitude: lifted to the lowest level + layer_m that puts no layer on a level.
    ("work:\n  - {lat: -30.0725, lon: -51.1195, alt: 47}\n  - {lat: -30.0730, lon: -51.1190, alt: 20}\n", [52, 57]),
    # None on a level: not lifted.
    ("work:\n  - {lat: -30.0725, lon: -51.1195, alt: 35}\n  - {lat: -30.0730, lon: -51.1190, alt: 60}\n", [40, 45]),
    ("work:\n  - [-30.0725, -51.1195]\n  - [-30.0730, -51.1190]\n", [40, 45]),  # flown on each one's layer
])
def test_the_layers_are_lifted_over_the_works_own_level(tmp_path, work, layers):
    fleet = load_fleet(_with_work(fleet_file(tmp_path), work), leaf_registry())
    assert [v.parameters["altitude_m"] for v in fleet.vehicles] == layers
    assert [v.parameters["return_altitude_m"] for v in fleet.vehicles] == layers
    # As each vehicle's own mission file says it, so its executive flies it.
    assert [v.given["altitude_m"] for v in fleet.vehicles] == layers


def test_a_lifted_layer_above_the_ceiling_says_it_was_lifted(tmp_path):
    path = _with_work(fleet_file(tmp_path, extra="separation: {layer_m: 45}\n"),
                      "work:\n  - {lat: -30.0725, lon: -51.1195, alt: 40}\n")
    errors = problems(path)
    assert any("fleet.yaml:8" in e and "layer is 130 m" in e and "lifted to 85 m" in e and "max_altitude_m 120" in e
               for e in errors), errors


def test_every_problem_is_said_at_once(tmp_path):
    vehicles = VEHICLES.replace("sysid: 2", "sysd: 2").replace("endurance_min: 12", "endurance_min: -1")
    errors = problems(fleet_file(tmp_path, vehicles, "lost_after_s: 0\n"))
    assert len(errors) >= 2, errors


def test_a_broken_base_mission_is_said_at_its_own_line(tmp_path):
    path = fleet_file(tmp_path, mission_params="  altitude_mm: 40\n")
    errors = problems(path)
    assert any("survey.yaml:" in e and "altitude_mm" in e and "the mission of" in e for e in errors), errors


def test_an_api_vehicle(tmp_path):
    (tmp_path / "bravo.token").write_text("secret\n")
    (tmp_path / "ca.pem").write_text("-----BEGIN CERTIFICATE-----\n")
    vehicles = VEHICLES.replace("    connection: udpin:0.0.0.0:14552\n    sysid: 2\n",
                                "    api: https://10.0.0.12:8470\n    token_file: bravo.token\n    ca: ca.pem\n")
    fleet = load_fleet(fleet_file(tmp_path, vehicles), leaf_registry())
    api = fleet.vehicles[1].api
    assert api is not None and api.url == "https://10.0.0.12:8470" and api.token_file == tmp_path / "bravo.token"
    assert fleet.vehicles[1].connection is None
    bad = vehicles.replace("ca: ca.pem", "fingerprint: AB:CD")
    assert any("fingerprint" in e and "sha256:" in e for e in problems(fleet_file(tmp_path, bad)))


def test_fleet_files_are_told_by_their_vehicles_key(tmp_path):
    assert is_fleet_file(ROOT / "missions" / "fleet.yaml")
    assert not is_fleet_file(ROOT / "missions" / "survey.yaml")
    assert not is_fleet_file(ROOT / "missions" / "path.poi")


def test_each_vehicles_mission_file_loads_and_checks(tmp_path, capsys):
    fleet = load_fleet(ROOT / "missions" / "fleet.yaml", leaf_registry())
    pois = fleet.work.read()
    for vehicle, share in zip(fleet.vehicles, (pois[:3], pois[3:6], pois[6:])):
        share = [*share[:-2], dataclasses.replace(share[-2], alt=35.0),
                 Poi(share[-1].lat, share[-1].lon, alt=35.0, hold_s=2.0, name="mast", in_run=True)]
        document = fleet.mission_document(vehicle, share)
        path = tmp_path / "elsewhere" / f"{vehicle.name}.yaml"
        path.parent.mkdir(exist_ok=True)
        path.write_text(yaml.safe_dump(document, sort_keys=False))
        mission = load_mission(path, leaf_registry())
        assert mission.parameters["altitude_m"] == mission.parameters["return_altitude_m"] == 40 + 5 * vehicle.index
        assert mission.connection.url == vehicle.connection
        assert mission.connection.target_system == vehicle.sysid
        read = mission.pois.read()
        assert [(p.lat, p.lon) for p in read] == [(p.lat, p.lon) for p in share]
        assert (read[-1].alt, read[-1].hold_s, read[-1].name, read[-1].in_run) == (35.0, 2.0, "mast", True)
        assert not read[-2].in_run and mission.parameters["transit_layer"] is True
        assert main(["check", str(path)]) == 0, capsys.readouterr().err
    charlie = load_mission(tmp_path / "elsewhere" / "charlie.yaml", leaf_registry())
    assert charlie.parameters["endurance_min"] == 12
