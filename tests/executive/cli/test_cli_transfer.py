"""`bt-exec upload` and `bt-exec download` against the simulator."""

import json
import struct
import sys

import pytest

from executive.cli.main import main
from tests.conftest import ROOT, read_trace, sim_url


def test_upload_mission_yaml_json(make_sim, capsys):
    sim = make_sim()
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert out["result"] == "accepted" and out["items"] == 13 and out["verified"] is True
    assert out["seconds"] > 0 and out["verify_s"] > 0
    stored = sim.model.mission
    assert len(stored) == 13 and stored[1].command == 22 and stored[1].z == 40  # the mission's altitude


def test_upload_poi_file_with_altitude(make_sim, tmp_path, capsys):
    sim = make_sim()
    poi = tmp_path / "p.poi"
    poi.write_bytes(struct.pack("<dddd", -30.073, -51.121, -30.074, -51.122))
    code = main(["upload", str(poi), "--connect", sim_url(sim), "--altitude", "25", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["items"] == 5
    assert [i.z for i in sim.model.mission[1:4]] == [25, 25, 25]


def test_upload_refused_prints_the_result(make_sim, capsys):
    sim = make_sim(faults=["nack:no_space"])
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["result"] == "no_space" and out["verified"] is False and out["items_sent"] == 0


def test_a_refused_upload_says_none_was_sent(make_sim, capsys):
    # Once "upload no_space: 13 items in 0.0006 s", as if 13 had gone up.
    sim = make_sim(faults=["nack:no_space"])
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim)])
    out = capsys.readouterr().out
    assert code == 1 and "upload no_space: refused at MISSION_COUNT (13 items), none sent" in out, out


def test_an_upload_refused_for_now_is_sent_again_and_said(make_sim, capsys):
    sim = make_sim(faults=["nack:denied"])
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["result"] == "accepted" and out["verified"] and out["refusals"] == ["denied"]
    assert len(sim.model.mission) == 13


def test_no_space_is_never_sent_again_and_says_why(make_sim, capsys):
    sim = make_sim(faults=["nack:no_space"])
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim)])
    out = capsys.readouterr().out
    assert code == 1 and "the autopilot has no room for 13 items: not sent again" in out, out
    assert sim.model.mission == []


def test_bad_mission_is_refused_before_connecting(make_sim, tmp_path, capsys):
    sim = make_sim()
    bad = tmp_path / "m.yaml"
    bad.write_text("name: x\ntree: nowhere.yaml\npois: [[1, 2]]\n")
    assert main(["upload", str(bad), "--connect", sim_url(sim)]) == 2
    assert "m.yaml:2:7" in capsys.readouterr().err
    assert not [r for r in read_trace(sim.trace_path) if r.get("dir") == "in"]  # nothing was sent


def test_download_writes_qgc_wpl(make_sim, tmp_path, capsys):
    sim = make_sim()
    assert main(["upload", str(ROOT / "missions" / "inspect.yaml"), "--connect", sim_url(sim)]) == 0
    capsys.readouterr()
    out_file = tmp_path / "m.waypoints"
    assert main(["download", "--connect", sim_url(sim), "-o", str(out_file), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["items"] == 11
    lines = out_file.read_text().splitlines()
    assert lines[0] == "QGC WPL 110" and len(lines) == 12
    row = lines[2].split("\t")
    assert row[0] == "1" and row[3] == "22" and float(row[10]) == 25.0  # take-off to 25 m
    last = lines[-1].split("\t")
    assert last[3] == "21" and abs(float(last[8]) - -30.0732) < 1e-7  # LAND at the last PoI


def test_upload_waits_for_standby_before_mission_count(make_sim, capsys):
    # A booting ArduCopter ignores MISSION_COUNT while it calibrates: send it once, after boot.
    sim = make_sim(speedup=1, boot_s=2.0)
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["result"] == "accepted", out
    counts = [r for r in read_trace(sim.trace_path) if r.get("dir") == "in" and r["type"] == "MISSION_COUNT"]
    assert len(counts) == 1 and counts[0]["sim"] >= 2.0


def test_upload_reports_what_the_read_back_got_wrong(make_sim, capsys, monkeypatch):
    from executive.sim import storage
    sim = make_sim()
    real_store = storage.store

    def faulty(fields, seq, mission_type):  # an autopilot that keeps the wrong latitude for seq 3
        result, item = real_store(fields, seq, mission_type)
        if seq == 3:
            item.x += 100
        return result, item
    monkeypatch.setattr(sim.server, "store", faulty)
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["verified"] is False
    assert out["verify_error"].startswith("item 3 (NAV_WAYPOINT): latitude (degE7) sent ")


def test_check_says_what_ardupilot_will_not_keep(tmp_path, capsys):
    import yaml
    doc = yaml.safe_load((ROOT / "missions" / "inspect.yaml").read_text())
    doc["tree"] = str(ROOT / "trees" / "survey.yaml")
    doc["parameters"].update(acceptance_radius_m=1.5, hold_s=2.5)
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump(doc))
    assert main(["check", str(path)]) == 0
    notes = [line for line in capsys.readouterr().out.splitlines() if ": note: " in line]
    assert len(notes) == 2 and any("WPNAV_RADIUS" in n for n in notes) and any("whole seconds" in n for n in notes)
    assert main(["check", str(ROOT / "missions" / "survey.yaml")]) == 0
    assert "note:" not in capsys.readouterr().out
    doc["autopilot"] = "px4"  # PX4 keeps both as given
    path.write_text(yaml.safe_dump(doc))
    assert main(["check", str(path)]) == 0
    assert "note:" not in capsys.readouterr().out


def _mission_for(tmp_path, autopilot):
    text = (ROOT / "missions" / "survey.yaml").read_text()
    text = text.replace("tree: ../trees/survey.yaml", f"tree: {ROOT / 'trees' / 'survey.yaml'}")
    text = text.replace("file: path.poi", f"file: {ROOT / 'missions' / 'path.poi'}")
    path = tmp_path / "m.yaml"
    path.write_text(text + f"autopilot: {autopilot}\n")
    return path


def test_a_mission_for_another_autopilot_is_exit_2_with_nothing_sent(make_sim, tmp_path, capsys):
    sim = make_sim()  # an ArduCopter
    mission = _mission_for(tmp_path, "px4")
    assert main(["run", str(mission), "--connect", sim_url(sim)]) == 2
    assert main(["upload", str(mission), "--connect", sim_url(sim)]) == 2
    err = capsys.readouterr().err
    assert "the mission is for px4 (autopilot: px4), but the autopilot found" in err and "is ardupilot" in err
    acting = {"COMMAND_LONG", "COMMAND_INT", "SET_MODE", "MISSION_COUNT", "MISSION_ITEM_INT"}
    assert not [r for r in read_trace(sim.trace_path) if r.get("dir") == "in" and r["type"] in acting]


def test_a_mission_for_this_autopilot_flies_the_upload(make_sim, tmp_path, capsys):
    sim = make_sim()
    assert main(["upload", str(_mission_for(tmp_path, "ardupilot")), "--connect", sim_url(sim), "--json"]) == 0


def test_autopilot_must_be_one_of_the_known(tmp_path, capsys):
    assert main(["check", str(_mission_for(tmp_path, "inav"))]) == 2
    assert "autopilot must be one of 'ardupilot', 'px4', 'any'" in capsys.readouterr().err


def _own_wpl(tmp_path):
    f = tmp_path / "own.waypoints"
    f.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30.0732\t-51.1178\t10\t1\n"
                 "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1\n"
                 "2\t0\t3\t16\t3\t0\t0\t0\t-30.0725\t-51.1190\t20\t1\n"
                 "3\t0\t0\t177\t2\t1\t0\t0\t0\t0\t0\t1\n"
                 "4\t0\t0\t20\t0\t0\t0\t0\t0\t0\t0\t1\n")
    return f


def test_upload_a_waypoints_file_as_it_is(make_sim, tmp_path, capsys):
    sim = make_sim()
    code = main(["upload", str(_own_wpl(tmp_path)), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["items"] == 5 and out["verified"], out
    stored = sim.model.mission
    assert [i.command for i in stored] == [16, 22, 16, 177, 20]
    assert stored[2].param1 == 3 and stored[3].param1 == 2  # the hold, and DO_JUMP's target


def test_upload_a_waypoints_files_waypoints_as_pois(make_sim, tmp_path, capsys):
    sim = make_sim()
    code = main(["upload", str(_own_wpl(tmp_path)), "--use", "pois", "--altitude", "30", "--connect",
                 sim_url(sim), "--json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["items"] == 4  # home, take-off, 1 PoI, RTL
    assert [i.command for i in sim.model.mission] == [16, 22, 16, 20]


def test_upload_a_plan_to_px4(make_sim, tmp_path, capsys):
    sim = make_sim(autopilot="px4")
    plan = tmp_path / "survey.plan"
    assert main(["plan", str(ROOT / "missions" / "survey.yaml"), "--autopilot", "px4", "-o", str(plan)]) == 0
    capsys.readouterr()
    code = main(["upload", str(plan), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["verified"] and out["items"] == 12  # no home slot on PX4
    assert sim.model.mission[0].command == 22


def test_upload_gives_px4_its_rally_points_in_the_frame_its_rtl_takes(make_sim, tmp_path, capsys):
    sim = make_sim(autopilot="px4")
    rally = tmp_path / "rally.plan"
    rally.write_text(json.dumps({"fileType": "Plan", "version": 1, "groundStation": "test",
                                 "mission": {"version": 2, "items": [], "plannedHomePosition": [-30.072, -51.12, 10]},
                                 "geoFence": {"version": 2, "polygons": [], "circles": []},
                                 "rallyPoints": {"version": 2, "points": [[-30.0725, -51.1195, 30.5]]}}))
    code = main(["upload", str(rally), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["rally"] == {"result": "accepted", "items": 1, "verified": True}, out
    (kept,) = sim.server.stores[2]
    assert (kept.frame, kept.z) == (3, 30.5)  # GLOBAL_RELATIVE_ALT as sent: PX4 1.17's RTL lands there


def test_a_downloaded_plan_reads_back_as_what_was_uploaded(make_sim, tmp_path, capsys):
    sim = make_sim()
    assert main(["upload", str(_own_wpl(tmp_path)), "--connect", sim_url(sim)]) == 0
    out_file = tmp_path / "back.plan"
    assert main(["download", "--connect", sim_url(sim), "-o", str(out_file)]) == 0
    capsys.readouterr()
    assert main(["show", str(out_file), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert [i["command"] for i in shown["items"]] == [22, 16, 177, 20]
    assert shown["items"][1]["lat"] == -30.0725 and shown["items"][1]["params"][0] == 3
    assert shown["home"] is not None


def test_download_to_an_unknown_suffix_is_refused_before_connecting(tmp_path, capsys):
    assert main(["download", "--connect", "udpin:127.0.0.1:9", "-o", str(tmp_path / "x.gpx")]) == 2
    assert "expected a name ending" in capsys.readouterr().err


def test_download_to_kml_gives_the_mission_on_board_for_google_earth(make_sim, tmp_path, capsys):
    sim = make_sim()
    assert main(["upload", str(ROOT / "missions" / "inspect.yaml"), "--connect", sim_url(sim)]) == 0
    out_file = tmp_path / "on-board.kml"
    assert main(["download", "--connect", sim_url(sim), "-o", str(out_file)]) == 0
    assert "not written" not in capsys.readouterr().out
    from executive.mission.files import read_mission_file
    shown = read_mission_file(out_file)
    assert len(shown.pois) >= 3 and all(p.alt == 25.0 for p in shown.pois), shown.pois
    assert "<altitudeMode>relativeToGround</altitudeMode>" in out_file.read_text()


def test_upload_draws_a_progress_bar_on_a_terminal(make_sim, capsys, monkeypatch):
    sim = make_sim()
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim)]) == 0
    err = capsys.readouterr().err
    assert "\rupload [####################] 13/13\n" in err and "\rread-back [" in err


def _mission(tmp_path, pois, **parameters):
    """A survey mission over inline ``pois``, with the flagship's parameters and ``parameters`` over them."""
    import yaml
    values = {"altitude_m": 40, "end": "rtl", "battery_low_pct": 25, "battery_critical_pct": 10,
              "max_distance_m": 800, "max_altitude_m": 120, **parameters}
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({"name": "far", "tree": str(ROOT / "trees" / "survey.yaml"),
                                    "pois": [list(p) for p in pois], "parameters": values}))
    return path


def _mission_counts(sim):
    return [r for r in read_trace(sim.trace_path) if r.get("dir") == "in" and r["type"] == "MISSION_COUNT"]


def test_upload_holds_a_mission_to_its_max_distance_from_the_vehicles_home(make_sim, tmp_path, capsys):
    # The simulator's home is at -30.072, -51.12; the PoI is about 5 km north of it. Alone, nothing in the file
    # says it is far: only the vehicle's home does.
    sim = make_sim(speedup=1, gps_delay_s=1.0)
    mission = _mission(tmp_path, [(-30.027, -51.12)])
    code = main(["upload", str(mission), "--connect", sim_url(sim)])
    err = capsys.readouterr().err
    assert code == 2 and "beyond max_distance_m 800 m" in err and "PoI 1" in err, err
    assert "no home or position" not in err  # it waited for home, as the flight does
    assert not _mission_counts(sim)  # nothing was sent


def test_upload_refuses_a_mission_the_battery_cannot_fly(make_sim, tmp_path, capsys):
    # Two PoIs 20 km out and back: far more than a pack flies.
    sim = make_sim()
    mission = _mission(tmp_path, [(-30.25, -51.12), (-30.25, -51.0)], max_distance_m=0)
    code = main(["upload", str(mission), "--connect", sim_url(sim)])
    err = capsys.readouterr().err
    assert code == 2 and "not enough battery" in err, err
    assert not _mission_counts(sim)


def test_upload_waits_for_home_and_sends_nothing_without_one(make_sim, capsys):
    sim = make_sim(gps_delay_s=3600.0)  # no GPS fix: no position, no home
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim),
                 "--standby-timeout", "1"])
    err = capsys.readouterr().err
    assert code == 1 and "no home yet" in err and "nothing was uploaded" in err, err
    assert not _mission_counts(sim)


def test_upload_of_a_files_own_items_needs_no_home(make_sim, tmp_path, capsys):
    sim = make_sim(gps_delay_s=3600.0)
    wpl = tmp_path / "m.waypoints"
    wpl.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t-30.072\t-51.12\t70\t1\n"
                   "1\t0\t3\t22\t0\t0\t0\t0\t0\t0\t20\t1\n"
                   "2\t0\t3\t16\t0\t0\t0\t0\t-30.073\t-51.121\t20\t1\n"
                   "3\t0\t3\t20\t0\t0\t0\t0\t0\t0\t0\t1\n")
    code = main(["upload", str(wpl), "--connect", sim_url(sim), "--standby-timeout", "0.5", "--json"])
    assert code == 0 and json.loads(capsys.readouterr().out)["items"] == 4


def test_upload_refuses_a_swapped_csv_and_says_it_looks_swapped(make_sim, tmp_path, capsys):
    # Once a CSV with its columns the wrong way round (2,916 km away) uploaded, verified, exit 0.
    sim = make_sim()
    mission = _mission(tmp_path, [(-51.1185, -30.0735), (-51.1190, -30.0730)], max_distance_m=0)
    code = main(["upload", str(mission), "--connect", sim_url(sim)])
    err = capsys.readouterr().err
    assert code == 2 and "not enough battery" in err and "latitude and longitude swapped?" in err, err
    assert not _mission_counts(sim)


GEOFENCE_PLAN = ROOT.parent / "shared" / "fixtures" / "real-world" / "px4_plan" / \
    "PX4-Autopilot__multicopter_mission_geofence_avoid.plan"


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_a_plans_fence_goes_up_with_its_mission_and_comes_back_down_into_a_plan(make_sim, tmp_path, capsys,
                                                                                 autopilot):
    if not GEOFENCE_PLAN.exists():
        pytest.skip(f"{GEOFENCE_PLAN} is absent")
    sim = make_sim(autopilot=autopilot, home_lat=47.3977, home_lon=8.5456)
    code = main(["upload", str(GEOFENCE_PLAN), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    assert out["fence"] == {"result": "accepted", "items": 9, "verified": True}  # 4 + 4 vertices and a circle
    assert "rally" in out and out["rally"]["items"] == 0
    assert len(sim.server.stores[1]) == 9
    back = tmp_path / "back.plan"
    assert main(["download", "--connect", sim_url(sim), "-o", str(back), "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert (got["fence_shapes"], got["rally_points"]) == (3, 0), got
    assert main(["show", str(back), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert sorted((s["kind"], s["inclusion"]) for s in shown["fence"]) == [
        ("circle", False), ("polygon", False), ("polygon", True)]


def test_upload_takes_a_rally_file_and_download_to_a_waypoints_file_says_what_it_leaves_out(make_sim, tmp_path,
                                                                                             capsys):
    sim = make_sim()
    rally = tmp_path / "rally.plan"
    rally.write_text(json.dumps({"fileType": "Plan", "version": 1, "groundStation": "test",
                                 "mission": {"version": 2, "items": [], "plannedHomePosition": [-30.072, -51.12, 10]},
                                 "geoFence": {"version": 2, "polygons": [], "circles": []},
                                 "rallyPoints": {"version": 2, "points": [[-30.0725, -51.1195, 30.5]]}}))
    code = main(["upload", str(ROOT / "missions" / "survey.yaml"), "--rally", str(rally), "--connect", sim_url(sim),
                 "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["rally"] == {"result": "accepted", "items": 1, "verified": True}, out
    assert sim.server.stores[2][0].z == 30.0  # ArduCopter keeps whole metres
    assert main(["download", "--connect", sim_url(sim), "-o", str(tmp_path / "m.waypoints")]) == 0
    assert "0 fence shapes and 1 rally points not written: a QGC WPL holds the mission only" in capsys.readouterr().err


def test_a_fence_only_file_uploads_its_fence_and_leaves_the_mission_alone(make_sim, capsys):
    plan = ROOT.parent / "shared" / "fixtures" / "real-world" / "qgc_plan" / "qgroundcontrol__ce_geofence_rd_2.plan"
    if not plan.exists():
        pytest.skip(f"{plan} is absent")
    sim = make_sim()
    assert main(["upload", str(ROOT / "missions" / "survey.yaml"), "--connect", sim_url(sim)]) == 0
    before = list(sim.model.mission)
    capsys.readouterr()
    code = main(["upload", str(plan), "--connect", sim_url(sim), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["result"] == "not_sent" and out["fence"] == {"result": "accepted", "items": 8,
                                                                          "verified": True}, out
    assert sim.model.mission == before and len(sim.server.stores[1]) == 8


def test_upload_says_each_list_in_a_line(make_sim, tmp_path, capsys):
    plan = ROOT.parent / "shared" / "fixtures" / "real-world" / "qgc_plan" / "qgroundcontrol__ce_geofence_rd_2.plan"
    if not plan.exists():
        pytest.skip(f"{plan} is absent")
    sim = make_sim()
    assert main(["upload", str(plan), "--connect", sim_url(sim)]) == 0
    out = capsys.readouterr().out
    assert "fence accepted: 8 items, verified" in out and "rally accepted: 0 items, verified" in out, out
