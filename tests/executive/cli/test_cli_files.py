"""`bt-exec show` and `bt-exec plan`: files read and missions planned without connecting."""

import json
import math

import pytest

from executive.cli.main import main
from tests.conftest import ROOT, SHARED

REAL = SHARED / "fixtures" / "real-world"


def _json(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, (json.loads(out.out) if code == 0 else None), out.err


def test_show_json_gives_every_item_with_its_source_line(capsys, tmp_path):
    f = tmp_path / "m.waypoints"
    f.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30.07\t-51.11\t10\t1\n"
                 "1\t0\t3\t22\t0\t0\t0\tnan\t0\t0\t30\t1\n2\t0\t3\t16\t2\t0\t0\t0\t-30.08\t-51.12\t30\t1\n")
    code, out, _ = _json(capsys, "show", str(f), "--json")
    assert code == 0 and out["format"] == "wpl"
    assert out["home"]["where"] == f"{f}:2" and out["home"]["lat"] == -30.07
    take_off, wp = out["items"]
    assert take_off == {"where": f"{f}:3", "command": 22, "name": "NAV_TAKEOFF", "frame": 3,
                        "frame_name": "GLOBAL_RELATIVE_ALT", "lat": 0.0, "lon": 0.0, "alt": 30.0,
                        "params": [0.0, 0.0, 0.0, None], "autocontinue": 1}
    assert wp["params"][0] == 2 and out["pois"][0]["hold_s"] == 2


def test_show_refuses_bad_input_with_exit_2(capsys, tmp_path):
    f = tmp_path / "m.waypoints"
    f.write_text("0\t1\t0\t16\t0\t0\t0\t0\t-30.07\t-51.11\t10\t1\n")
    code, _, err = _json(capsys, "show", str(f))
    assert code == 2 and f"{f}:1: " in err and "header" in err


def test_show_of_a_mission_yaml_shows_its_poi_file(capsys):
    code, out, _ = _json(capsys, "show", str(ROOT / "missions" / "survey.yaml"), "--json")
    assert code == 0 and out["format"] == "float64" and len(out["pois"]) == 10


@pytest.mark.parametrize("suffix", [".waypoints", ".plan"])
@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_what_plan_writes_show_reads_back_identically(capsys, tmp_path, suffix, autopilot):
    out_file = tmp_path / f"survey{suffix}"
    code, planned, err = _json(capsys, "plan", str(ROOT / "missions" / "survey.yaml"), "--home=-30.0732,-51.1178",
                               "--autopilot", autopilot, "-o", str(out_file), "--json")
    assert code == 0, err
    items = [i for i in planned["items"] if i["role"] != "home"]
    code, shown, _ = _json(capsys, "show", str(out_file), "--json")
    assert code == 0

    def fields(item):
        return {k: item[k] for k in ("command", "frame", "lat", "lon", "alt", "params", "autocontinue")}
    assert [fields(i) for i in shown["items"]] == [fields(i) for i in items]
    assert (shown["home"]["lat"], shown["home"]["lon"]) == (-30.0732, -51.1178)


def test_plan_json_gives_roles_route_and_estimate(capsys):
    code, out, _ = _json(capsys, "plan", str(ROOT / "missions" / "survey.yaml"), "--home=-30.0732,-51.1178",
                         "--json")
    assert code == 0 and out["autopilot"] == "ardupilot"
    roles = [i["role"] for i in out["items"]]
    assert roles[:2] == ["home", "take-off"] and roles[-1] == "end"
    assert sum(r.startswith("PoI ") for r in roles) == 10 and "path.poi: byte" in roles[2]
    route = out["route"]
    assert sorted(route["order"]) == list(range(1, 11)) and route["method"] == "best" and route["closed"]
    assert 800 < route["length_m"] < 1500 and route["flight_time_s"] > route["length_m"] / 5
    # The planned order is what the items fly.
    pois = [i for i in out["items"] if i["role"].startswith("PoI ")]
    assert [p["role"].split(":")[0] for p in pois] == [f"PoI {n}" for n in range(1, 11)]


def test_plan_without_a_home_says_where_it_planned_from(capsys):
    code, out, _ = _json(capsys, "plan", str(ROOT / "missions" / "survey.yaml"), "--json")
    assert code == 0 and any("planned from PoI 1" in n for n in out["notes"])


def test_plan_of_a_bad_mission_is_exit_2(capsys, tmp_path):
    bad = tmp_path / "m.yaml"
    bad.write_text("name: x\ntree: nowhere.yaml\npois: [[1, 2]]\n")
    assert main(["plan", str(bad)]) == 2


@pytest.mark.skipif(not REAL.is_dir(), reason=f"{REAL} is absent")
def test_plan_of_a_file_flown_as_it_is(capsys, tmp_path):
    m = tmp_path / "m.yaml"
    m.write_text(f"name: far origin\ntree: {ROOT / 'trees' / 'survey.yaml'}\n"
                 f"pois: {{file: {REAL / 'ardupilot_autotest' / 'ardupilot__FarOrigin__copter_mission.txt'}, "
                 f"use: mission}}\nparameters: {{altitude_m: 20}}\n")
    code, out, err = _json(capsys, "plan", str(m), "--json")
    assert code == 0, err
    assert [i["name"] for i in out["items"]][:3] == ["NAV_WAYPOINT", "NAV_TAKEOFF", "NAV_WAYPOINT"]
    assert len(out["items"]) == 13 and out["items"][1]["role"].endswith("copter_mission.txt:3")
    assert out["route"]["method"] == "as-given"
    assert math.isclose(out["items"][0]["alt"], 1015.56, abs_tol=0.01)  # the file's home row at seq 0


def test_flight_logs_never_overwrite_an_earlier_flight(tmp_path):
    from executive.cli.paths import flight_log_path
    t = 1765780000.0
    stamped = flight_log_path(str(tmp_path / "flight-{time}.jsonl"), t)
    assert stamped.parent == tmp_path and stamped.name.startswith("flight-20") and not stamped.exists()
    folder = flight_log_path(str(tmp_path / "flights") + "/", t)
    assert folder.parent == tmp_path / "flights" and folder.suffix == ".jsonl"
    fixed = tmp_path / "run.jsonl"
    fixed.write_text("an earlier flight\n")
    beside = flight_log_path(str(fixed), t)
    assert beside != fixed and beside.name.startswith("run-") and fixed.read_text() == "an earlier flight\n"
    beside.write_text("x")
    again = flight_log_path(str(fixed), t)
    assert again not in (fixed, beside)


def test_ports_lists_what_pyserial_sees(capsys, monkeypatch):
    from serial.tools import list_ports
    from serial.tools.list_ports_common import ListPortInfo
    pixhawk = ListPortInfo("/dev/ttyACM0")
    pixhawk.description, pixhawk.manufacturer, pixhawk.product = "ArduPilot Pixhawk1", "ArduPilot", "Pixhawk1"
    uart = ListPortInfo("/dev/ttyAMA0")
    monkeypatch.setattr(list_ports, "comports", lambda: [uart, pixhawk])
    assert main(["ports"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "/dev/ttyACM0 — ArduPilot Pixhawk1" and out[1].startswith("/dev/ttyAMA0 — ")
    assert main(["ports", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows[0]["device"] == "/dev/ttyACM0" and rows[0]["product"] == "Pixhawk1"


def test_replay_of_a_file_that_is_no_flight_log_is_exit_2(tmp_path, capsys):
    bad = tmp_path / "x.jsonl"
    bad.write_text('{"a": 1}\n')
    assert main(["replay", str(bad)]) == 2
    assert "x.jsonl:1: a JSON line without 'tick'" in capsys.readouterr().err


def _csv_mission(tmp_path, n, spread=0.005, max_distance_m=0):
    """A survey mission over ``n`` PoIs of a CSV, on a grid about ``spread`` degrees wide."""
    import random
    r = random.Random(n)
    (tmp_path / "p.csv").write_text("lat,lon\n" + "".join(
        f"{-30.07 + r.uniform(-spread, spread):.7f},{-51.12 + r.uniform(-spread, spread):.7f}\n" for _ in range(n)))
    m = tmp_path / "m.yaml"
    m.write_text(f"name: many\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: {{file: p.csv}}\n"
                 f"parameters: {{altitude_m: 30, max_distance_m: {max_distance_m}, endurance_min: 100000}}\n")
    return m


@pytest.mark.parametrize("command", ["plan", "check"])
def test_more_pois_than_a_route_is_planned_over_is_exit_2_naming_the_count_and_the_limit(command, capsys, tmp_path):
    # Once `plan` died allocating 74.5 GiB for the distance matrix of 100,000 PoIs, and `check` said ok.
    code = main([command, str(_csv_mission(tmp_path, 100_000))])
    err = capsys.readouterr().err
    assert code == 2 and "100000 PoIs: more than bt-exec plans a route over (at most 10000" in err, err
    assert "p.csv" in err


def test_plan_says_when_the_mission_is_more_than_arducopter_stores(capsys, tmp_path):
    code, out, err = _json(capsys, "plan", str(_csv_mission(tmp_path, 700)), "--json", "--autopilot", "ardupilot")
    assert code == 0, err
    assert len(out["items"]) > 650
    assert any("more than ArduCopter 4.1 SITL stores (650)" in note for note in out["notes"]), out["notes"]
    code, out, err = _json(capsys, "plan", str(_csv_mission(tmp_path, 700)), "--json", "--autopilot", "px4")
    assert code == 0 and not [n for n in out["notes"] if "stores" in n], out["notes"]


def test_check_of_a_poi_file_points_to_show(capsys, tmp_path):
    p = tmp_path / "pois.csv"
    p.write_text("lat,lon\n-30.07,-51.12\n")
    assert main(["check", str(p)]) == 2
    assert f"`bt-exec show {p}` reads and checks it" in capsys.readouterr().err


def test_a_poi_with_latitude_and_longitude_swapped_gets_the_hint(capsys, tmp_path):
    from executive.mission.geodesy import swapped_hint
    assert "latitude and longitude swapped? as -30.0700000, -51.1200000" in swapped_hint(-51.12, -30.07, -30.07, -51.12)
    assert swapped_hint(-33.87, 151.21, -30.07, -51.12) == ""  # far, but Sydney is no swap of Porto Alegre
    assert swapped_hint(-30.08, -51.12, -30.07, -51.12) == ""  # near
    (tmp_path / "p.csv").write_text("lat,lon\n-51.1200,-30.0700\n-51.1210,-30.0710\n")  # the columns swapped
    m = tmp_path / "m.yaml"
    m.write_text(f"name: swapped\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: {{file: p.csv}}\n"
                 f"parameters: {{altitude_m: 30}}\n")
    code, out, err = _json(capsys, "plan", str(m), "--json", "--home=-30.07,-51.12")
    assert code == 0, err
    note = next(n for n in out["notes"] if "not enough battery on a full pack" in n)
    assert "a flight refuses it; PoI 1" in note and "latitude and longitude swapped?" in note, note
    m.write_text(m.read_text().replace("altitude_m: 30", "altitude_m: 30, max_distance_m: 1000"))
    code, out, err = _json(capsys, "plan", str(m), "--json", "--home=-30.07,-51.12")
    assert code == 2 and "beyond max_distance_m 1000 m; latitude and longitude swapped?" in err, err


def test_check_with_a_home_runs_the_flights_distance_and_battery_checks(capsys, tmp_path):
    survey = str(ROOT / "missions" / "survey.yaml")
    assert main(["check", survey, "--home=-30.072,-51.12"]) == 0
    out = capsys.readouterr().out
    assert "note: from home -30.0720000, -51.1200000: 10 PoIs, 1022 m" in out and "% of a full pack" in out, out
    assert main(["check", survey, "--home=-30.02,-51.12"]) == 2  # about 5.8 km north: beyond max_distance_m 800
    assert "is 5827 m from home, beyond max_distance_m 800 m" in capsys.readouterr().err
    far = _csv_mission(tmp_path, 30, spread=0.05)  # PoIs over 10 km: more than a 15-minute pack flies
    (tmp_path / "m.yaml").write_text((tmp_path / "m.yaml").read_text().replace("endurance_min: 100000",
                                                                               "endurance_min: 15"))
    assert main(["check", str(far), "--home=-30.07,-51.12"]) == 0
    assert "note: not enough battery on a full pack" in capsys.readouterr().out
    assert main(["check", survey, "--home", "north"]) == 2
    assert "--home 'north': expected LAT,LON[,ALT]" in capsys.readouterr().err


RALLIED = """name: a rally point near the far PoI
tree: {tree}
pois: [[-30.0722, -51.1185], [-30.0740, -51.1175]]
rally:
  - [-30.0742, -51.1175, 20]
parameters: {{altitude_m: 25, end: rtl, max_distance_m: 800}}
"""


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_plans_farthest_return_counts_the_rally_points_each_autopilot_is_given(capsys, tmp_path, autopilot):
    """PX4 1.17's RTL lands at a rally point sent in frame 3 (tests/sitl/test_rally.py), as ArduCopter's does."""
    mission = tmp_path / "rallied.yaml"
    mission.write_text(RALLIED.format(tree=ROOT / "trees" / "survey.yaml"))
    code, out, err = _json(capsys, "plan", str(mission), "--home=-30.0722,-51.1200", "--autopilot", autopilot,
                           "--json")
    assert code == 0, err
    assert [r["role"].split(":")[0] for r in out["rally"]] == ["rally point 1"]
    # The far PoI is 328 m from home and 22 m from the rally point; the near one 145 m from home.
    assert 140 < out["route"]["farthest_return_m"] < 200, out["route"]


@pytest.mark.parametrize(("name", "text", "said"), [
    ("h.csv", "lat,lon\n", "no PoIs"),
    ("e.waypoints", "QGC WPL 110\n", "no waypoints with a position to take as PoIs"),
])
def test_show_refuses_a_file_with_nothing_in_it_as_check_does(tmp_path, capsys, name, text, said):
    (tmp_path / name).write_text(text)
    mission = tmp_path / "m.yaml"
    mission.write_text(f"name: h\ntree: {ROOT / 'trees' / 'survey.yaml'}\npois: {{file: {name}}}\n"
                       "parameters: {altitude_m: 30}\n")
    assert main(["check", str(mission)]) == 2
    checked = capsys.readouterr().err
    assert main(["show", str(tmp_path / name)]) == 2
    shown = capsys.readouterr()
    assert shown.err == checked and f"{tmp_path / name}: {said}" in shown.err and "0 PoIs" not in shown.out, shown
