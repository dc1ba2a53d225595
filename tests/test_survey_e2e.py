"""Whole flights: the executive (a bt-exec process) against the simulator."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from executive.mission.geodesy import distance_m
from tests.conftest import ROOT, read_trace, sim_url

HOME = (-30.0720, -51.1200)
# Pictures a person should be able to look at after a run (CI keeps the folder).
ARTIFACTS = ROOT / "test-artifacts"
ARTIFACTS.mkdir(exist_ok=True)
pytestmark = [pytest.mark.timeout(120), pytest.mark.slow]


def survey_with(tmp_path, **params):
    """missions/survey.yaml with some parameters changed, written beside the test."""
    import yaml
    doc = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    doc["tree"] = str(ROOT / "trees" / "survey.yaml")
    doc["pois"]["file"] = str(ROOT / "missions" / "path.poi")
    doc["parameters"].update(params)
    path = tmp_path / "mission.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def fly(make_sim, tmp_path, faults=(), speedup=None, mission="survey.yaml", args=(), log="run.jsonl", seed=1,
        gps_delay_s=20, prearm_s=5, autopilot="ardupilot", cruise_mps=None, capacity=None, params=None, **_):
    """The mission flown on the stepped clock (one process, simulated time: as fast as the CPU allows, the same
    flight every time), with the simulator's trace. ``make_sim`` only marks the test slow; ``speedup`` is kept
    for the callers that gave one: simulated time needs none."""
    log = tmp_path / log
    trace = log.with_suffix(".trace.jsonl")
    sim = [f"--gps-delay={gps_delay_s}", f"--prearm={prearm_s}"]
    sim += [f"--cruise={cruise_mps}"] if cruise_mps is not None else []
    sim += [f"--capacity={capacity}"] if capacity is not None else []
    sim += [f"--param={k}={v}" for k, v in (params or {}).items()]
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / mission), "--sim",
                           "--sim-clock", "stepped", "--sim-seed", str(seed), "--sim-autopilot", autopilot,
                           "--sim-trace", str(trace), "--sim-args", " ".join(sim),
                           *[f"--sim-fault={f}" for f in faults], "--json", "--log", str(log), *args],
                          capture_output=True, text=True, timeout=110, cwd=ROOT)
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    return proc.returncode, summary, read_trace(trace), proc.stderr


def events(trace, name):
    return [r for r in trace if r.get("event") == name]


def commands(trace, after=None, tried=False):
    """Commands that reached the simulator; with ``tried``, also those a fault dropped on the way."""
    return [r for r in trace if r.get("dir") == "in" and r["type"] in ("COMMAND_LONG", "COMMAND_INT", "SET_MODE")
            and (tried or not r.get("dropped")) and (after is None or r["wall"] > after)]


def mode_commands(trace):
    return [int(r["fields"]["param2"]) for r in commands(trace) if r["fields"].get("command") == 176]


def from_home(e):
    return distance_m(HOME[0], HOME[1], e["lat"], e["lon"])


def test_survey_completes(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path)
    assert code == 0, err
    assert summary["result"] == "completed" and summary["emergency"] is None
    assert summary["pois_total"] == 10 and summary["pois_reached"] == 10
    assert summary["upload_s"] is not None and summary["upload_s"] < 2
    reached = [e["seq"] for e in events(trace, "item_reached")]
    assert reached == list(range(1, 13))  # take-off, 10 PoIs in file order, RTL
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2
    assert events(trace, "disarmed")[-1]["reason"] == "landed"
    assert mode_commands(trace) == [4, 3]  # GUIDED, AUTO: nothing else was commanded
    arms = [r for r in commands(trace) if r["fields"].get("command") == 400]
    assert len(arms) == 1
    with open(tmp_path / "run.jsonl") as lines:
        log = [json.loads(line) for line in lines]
    board = [r["blackboard"] for r in log if "blackboard" in r]
    assert {"transfer_progress": [13, 13]} in board
    progress = [b["progress"]["pois_reached"] for b in board if "progress" in b]
    assert progress == sorted(progress) and progress[-1] == 10


def test_battery_low_returns_home(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["battery:25@90"])
    assert code == 1, err
    assert summary["emergency"] == "battery_low" and summary["result"] == "aborted"
    assert 6 in mode_commands(trace)  # RTL
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2
    assert summary["pois_reached"] < summary["pois_total"]


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_an_rtl_climbs_to_the_return_altitude_set_before_arming(make_sim, tmp_path, autopilot):
    # ArduCopter: battery low at 90 s, the executive's RTL; PX4: the mission's own RTL item. Either climbs from
    # the survey's 40 m to return_altitude_m (RTL_ALT 5500 cm, RTL_RETURN_ALT 55 m) before it flies home.
    mission = survey_with(tmp_path, return_altitude_m=55)
    if autopilot == "px4":
        code, summary, trace, err = fly_px4(make_sim, tmp_path, mission=str(mission))
    else:
        code, summary, trace, err = fly(make_sim, tmp_path, mission=str(mission), faults=["battery:25@90"])
    assert code == (0 if autopilot == "px4" else 1), err
    assert summary["result"] == "completed" if autopilot == "px4" else summary["emergency"] == "battery_low"
    wrote = {e["param"]: e["value"] for e in events(trace, "param")}
    assert wrote["RTL_RETURN_ALT" if autopilot == "px4" else "RTL_ALT"] == (55.0 if autopilot == "px4" else 5500.0)
    armed = events(trace, "armed")[0]["sim"]
    assert all(e["sim"] < armed for e in events(trace, "param"))  # before arming
    rtl = next(e["sim"] for e in events(trace, "mode") if e["mode"] == "RTL")
    alts = [r["fields"]["relative_alt"] / 1000 for r in trace if r.get("type") == "GLOBAL_POSITION_INT"
            and r["sim"] >= rtl]
    assert alts[0] < 41 and 54.5 < max(alts) < 55.5, (alts[0], max(alts))
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2


def test_battery_critical_lands_where_it_is(make_sim, tmp_path):
    # At 95 s the vehicle is near the far end of the survey (~400 m out); 12% is below the low
    # threshold (RTL at once) and reaches critical ~23 s later, half-way home.
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["battery:12@95"])
    assert code == 1, err
    assert summary["emergency"] == "battery_critical"
    assert summary["emergencies"] == ["battery_low", "battery_critical"]
    modes = mode_commands(trace)
    assert modes[-2:] == [6, 9]  # RTL under way, then LAND
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) > 50, from_home(landed[0])


def test_pilot_override_stops_all_commands(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["mode:LOITER@90", "mode:LAND@110"])
    assert code == 1, err
    assert summary["emergency"] == "pilot_override"
    assert "pilot switched to LOITER" in summary["reason"]
    took_over = next(e for e in events(trace, "mode") if e["mode"] == "LOITER")
    assert commands(trace, after=took_over["wall"]) == []
    assert events(trace, "disarmed")  # it kept watching until the end


def test_outage_mid_mission_survives_and_completes(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["outage:8@80"], speedup=10)
    assert code == 0, err
    assert summary["result"] == "completed" and summary["link_outages"] == 1
    assert summary["pois_reached"] == 10
    uploads = [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_COUNT"]
    assert len(uploads) == 1  # never re-uploaded
    assert len([r for r in commands(trace) if r["fields"].get("command") == 400]) == 1  # never re-armed
    assert "link lost" in err and "link back" in err


def test_no_space_means_no_arming(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["nack:no_space"])
    assert code == 1, err
    assert "no_space" in summary["reason"]
    assert [r for r in commands(trace) if r["fields"].get("command") == 400] == []


@pytest.mark.parametrize("refusal", ["denied", "error"])
def test_a_first_upload_refused_for_now_is_sent_again_and_the_survey_flies(make_sim, tmp_path, refusal):
    """The simulator's nack answers only the first MISSION_COUNT: one fresh upload, a second later, flies."""
    code, summary, trace, err = fly(make_sim, tmp_path, faults=[f"nack:{refusal}"])
    assert code == 0, err[-2000:]
    assert summary["result"] == "completed" and summary["pois_reached"] == 10
    assert summary["upload_refusals"] == [refusal]
    counts = [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_COUNT"
              and r["fields"]["mission_type"] == 0]
    assert len(counts) == 2 and counts[1]["sim"] - counts[0]["sim"] >= 1.0  # a second on the flight's clock
    assert f"upload refused ({refusal}): sending it again in 1 s (1 of 2)" in err


def test_an_arm_answered_with_an_unknown_mav_result_is_retried_and_the_survey_flies(make_sim, tmp_path):
    """MAV_RESULT 42 does not exist (yet): taken as FAILED and retried; once it killed the reader (no_link)."""
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["ack:COMPONENT_ARM_DISARM=42"])
    assert code == 0, err
    assert summary["result"] == "completed" and summary["pois_reached"] == 10
    acks = [r["fields"]["result"] for r in trace if r.get("type") == "COMMAND_ACK" and r["dir"] == "out"
            and r["fields"]["command"] == 400]
    assert acks[:2] == [42, 0]
    assert "Traceback" not in err and "result 42" in err


def test_a_mission_start_answered_with_an_unknown_mav_result_is_asked_again_and_the_survey_flies(make_sim, tmp_path):
    """Campaign seed 7: 21 flights ended "MISSION_START refused: FAILED" on the vehicle armed on the ground."""
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["ack:MISSION_START=42"])
    assert code == 0, err[-2000:]
    assert summary["result"] == "completed" and summary["pois_reached"] == 10
    acks = [r["fields"]["result"] for r in trace if r.get("type") == "COMMAND_ACK" and r["dir"] == "out"
            and r["fields"]["command"] == 300]
    assert acks == [42, 0]


def test_arming_refused_at_first_is_retried(make_sim, tmp_path):
    code, _summary, trace, err = fly(make_sim, tmp_path, gps_delay_s=5, prearm_s=40)
    assert code == 0, err
    arms = [r for r in trace if r.get("type") == "COMMAND_ACK" and r["dir"] == "out"
            and r["fields"]["command"] == 400]
    results = [r["fields"]["result"] for r in arms]
    assert results[0] == 4 and results[-1] == 0 and len(results) >= 2  # FAILED ... ACCEPTED
    assert "PreArm: Need Alt Estimate" in err


def test_inspect_mission_hovers_photographs_and_lands_at_the_last_poi(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, mission="inspect.yaml")
    assert code == 0, err
    assert summary["pois_reached"] == 4
    stored = [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"]
    cmds = [r["fields"]["command"] for r in stored]
    # A photo at each PoI, as ArduPilot takes it in a mission (DO_DIGICAM_CONTROL), LAND last.
    assert cmds.count(203) == 4 and 2000 not in cmds and cmds[-1] == 21
    landed = events(trace, "landed")[0]
    assert distance_m(-30.07320, -51.11780, landed["lat"], landed["lon"]) < 2


def test_a_poi_beyond_the_geofence_from_the_real_home_is_refused_before_upload(make_sim, tmp_path):
    # path.poi has no home: check cannot tell, PlanRoute does once the autopilot's home is known.
    mission = survey_with(tmp_path, max_distance_m=250)
    code, summary, trace, err = fly(make_sim, tmp_path, mission=str(mission))
    assert code == 1, err
    assert "beyond max_distance_m 250 m" in summary["reason"]
    assert not [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_COUNT"]
    assert not [r for r in commands(trace) if r["fields"].get("command") == 400]  # never armed


def test_geofence_returns_home(make_sim, tmp_path):
    # A gust (or a GPS glitch) carries the vehicle 900 m east, beyond the 800 m fence.
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["push:900@90"])
    assert code == 1, err
    assert summary["emergency"] == "geofence" and "from home > 800 m" in summary["reason"]
    assert 6 in mode_commands(trace)
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2


def test_link_lost_for_good_is_exit_3(make_sim, tmp_path):
    mission = survey_with(tmp_path, link_lost_exit_s=4)
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["outage:60@80"], mission=str(mission))
    assert code == 3, err
    assert summary["result"] == "no_link" and summary["emergency"] == "link_lost"
    lost_at = next(r for r in trace if r.get("event") == "fault")["wall"]
    # The executive tried to send nothing after the link went (the outage drops what is sent, and the
    # trace keeps it): the autopilot's own failsafe was in charge. Its heartbeat went on at 1 Hz.
    assert commands(trace, after=lost_at, tried=True) == []
    tried = [r for r in trace if r.get("dir") == "in" and r.get("dropped") and r["wall"] > lost_at]
    assert tried and {r["type"] for r in tried} <= {"HEARTBEAT"}, {r["type"] for r in tried}


def test_gps_lost_in_auto_the_autopilot_lands_and_the_executive_yields(make_sim, tmp_path):
    # As ArduCopter SITL does (tests/sitl): the EKF failsafe switches to LAND where it is;
    # the executive sees a mode it did not command, commands nothing more and watches to the ground.
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["gps:lost@90"])
    assert code == 1, err
    assert summary["emergency"] == "pilot_override" and "LAND" in summary["reason"]
    failsafe = events(trace, "failsafe")
    assert failsafe and failsafe[0]["action"] == "LAND"
    assert events(trace, "disarmed") and from_home(events(trace, "landed")[-1]) > 50
    assert commands(trace, after=failsafe[0]["wall"] + 0.5) == []


def test_the_autopilots_own_battery_failsafe_takes_over_and_the_executive_yields(make_sim, tmp_path):
    # BATT_FS_LOW_ACT 2 (RTL) with a mAh threshold crossed mid-survey, while the charge still reads
    # far above the executive's own 25 %: ArduCopter returns by itself (as on SITL, tests/sitl).
    code, summary, trace, err = fly(make_sim, tmp_path, params={"BATT_FS_LOW_ACT": 2, "BATT_LOW_MAH": 4800})
    assert code == 1, err
    assert summary["emergency"] == "pilot_override" and "Battery Failsafe" in summary["reason"]
    assert summary["emergencies"] == ["pilot_override"]  # the executive's own battery branches did not fire
    fs = events(trace, "battery_failsafe")
    assert fs and fs[0]["level"] == "low" and fs[0]["action"] == 2
    assert events(trace, "disarmed") and from_home(events(trace, "landed")[-1]) < 5
    assert commands(trace, after=fs[0]["wall"] + 0.5) == []


def test_an_autopilot_that_reboots_in_the_air_ends_the_run_and_one_that_reboots_before_arming_is_flown(
        make_sim, tmp_path):
    # In the air: its motors stop and it falls where it is; four seconds of silence (the link lost), then a fresh
    # autopilot, disarmed. The run ends at once (it used to wait for ever in MonitorMission), commanding nothing.
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["reboot:4@120"], log="air.jsonl")
    assert code == 1 and summary["result"] == "aborted", err
    assert "disarmed" in summary["reason"] and summary["autopilot_reboots"] == 1, summary
    assert "the autopilot rebooted (its time since boot went back" in err
    crashed = events(trace, "crashed")
    acted = [r["fields"].get("command", r["type"]) for r in commands(trace, after=crashed[0]["wall"] + 0.5)
             if r["fields"].get("command") not in (511, 512)]  # asking for telemetry is not commanding
    assert crashed and acted == [], acted
    assert summary["duration_s"] < 200
    # Before arming (it waits for its position again, and its own stored mission), two seconds of silence:
    # under the link's three, so it is seen by its time since boot, and the streams it forgot asked for again.
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["reboot:2@15"], log="ground.jsonl")
    assert code == 0 and summary["result"] == "completed" and summary["pois_reached"] == 10, err
    assert summary["autopilot_reboots"] == 1 and summary["link_outages"] == 0, summary
    rebooted = events(trace, "rebooted")[0]["wall"]
    asked = {int(r["fields"]["param1"]) for r in commands(trace, after=rebooted)
             if r["fields"].get("command") == 511}  # MAV_CMD_SET_MESSAGE_INTERVAL
    assert 33 in asked and 1 in asked, asked  # GLOBAL_POSITION_INT, SYS_STATUS


# -- the same missions on the simulator's PX4 personality (as on PX4 SITL, tests/sitl) ------------
def fly_px4(make_sim, tmp_path, **kw):
    return fly(make_sim, tmp_path, autopilot="px4", gps_delay_s=2, prearm_s=4, boot_s=1, cruise_mps=5, **kw)


def test_survey_completes_on_px4_and_its_rtl_item_is_no_override(make_sim, tmp_path):
    code, summary, trace, err = fly_px4(make_sim, tmp_path)
    assert code == 0, err
    assert summary["result"] == "completed" and summary["pois_reached"] == 10 and summary["pois_unconfirmed"] == []
    assert "EMERGENCY" not in err
    modes = [e["mode"] for e in events(trace, "mode")]
    assert modes[-1] == "RTL"  # the mission's own RTL item switched PX4 to AUTO.RTL
    uploaded = [r for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"]
    assert uploaded[0]["fields"]["seq"] == 0 and uploaded[0]["fields"]["command"] == 22  # no home slot
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2
    assert events(trace, "disarmed")[-1]["reason"] == "landed"


def test_inspect_on_px4_photographs_with_image_start_capture(make_sim, tmp_path):
    code, _summary, trace, err = fly_px4(make_sim, tmp_path, mission="inspect.yaml")
    assert code == 0, err
    cmds = [r["fields"]["command"] for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"]
    assert cmds.count(2000) == 4 and 203 not in cmds and cmds[-1] == 21


def test_pilot_override_on_px4(make_sim, tmp_path):
    code, summary, trace, err = fly_px4(make_sim, tmp_path, faults=["mode:POSCTL@60", "mode:LAND@80"])
    assert code == 1 and summary["emergency"] == "pilot_override", err
    assert "pilot switched to POSCTL" in summary["reason"]
    took_over = next(e for e in events(trace, "mode") if e["mode"] == "POSHOLD")  # POSCTL, as the model flies it
    assert commands(trace, after=took_over["wall"]) == []
    assert events(trace, "disarmed")


def _file_mission(tmp_path, end="rtl"):
    """A WPL mission of our own near the simulator's home that ends on a waypoint (no RTL, no LAND)."""
    lat, lon = HOME
    rows = [(16, 0, 0, 0, lat, lon, 10), (22, 3, 0, 0, 0, 0, 20), (16, 3, 0, 0, lat, lon + 0.001, 20),
            (178, 2, 1, 5, 0, 0, 0), (16, 3, 0, 0, lat + 0.001, lon + 0.001, 20)]  # DO_CHANGE_SPEED 5 m/s between
    text = "QGC WPL 110\n" + "".join(
        f"{i}\t{int(i == 0)}\t{frame}\t{cmd}\t{p1}\t{p2}\t0\t0\t{la}\t{lo}\t{alt}\t1\n"
        for i, (cmd, frame, p1, p2, la, lo, alt) in enumerate(rows))
    (tmp_path / "own.waypoints").write_text(text)
    mission = tmp_path / "own.yaml"
    mission.write_text(f"name: own items\ntree: {ROOT / 'trees' / 'survey.yaml'}\n"
                       f"pois: {{file: own.waypoints, use: mission}}\n"
                       f"parameters: {{altitude_m: 20, end: {end}, max_distance_m: 800, max_altitude_m: 120}}\n")
    return mission


def test_a_mission_file_flown_as_it_is_and_brought_home_after_its_last_item(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, mission=str(_file_mission(tmp_path)))
    assert code == 0, err
    assert summary["result"] == "completed" and summary["pois_total"] == 2 and summary["pois_reached"] == 2
    uploaded = [r["fields"]["command"] for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"]
    assert uploaded == [16, 22, 16, 178, 16]  # the file's items as they are, its home row at seq 0
    assert mode_commands(trace) == [4, 3, 6]  # GUIDED, AUTO, then RTL after the last waypoint
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) < 2


def test_a_mission_file_flown_as_it_is_on_px4_lands_where_it_ends(make_sim, tmp_path):
    code, summary, trace, err = fly_px4(make_sim, tmp_path, mission=str(_file_mission(tmp_path, end="land")))
    assert code == 0, err
    assert summary["result"] == "completed" and "EMERGENCY" not in err
    uploaded = [r["fields"]["command"] for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"]
    assert uploaded == [22, 16, 178, 16]  # no home slot on PX4
    landed = events(trace, "landed")
    assert len(landed) == 1 and from_home(landed[0]) > 100  # landed at the last waypoint, not home


def test_replay_tells_the_flight_from_its_log(make_sim, tmp_path, capsys):
    from executive.cli.main import main
    code, summary, _trace, _err = fly(make_sim, tmp_path, faults=["battery:22@90"])
    assert code == 1 and summary["emergency"] == "battery_low"
    log = tmp_path / "run.jsonl"
    assert main(["replay", str(log), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    kinds = [e["kind"] for e in out["events"]]
    texts = [e["text"] for e in out["events"]]
    assert out["mission"] == "Campus do Vale survey" and out["summary"]["result"] == "aborted"
    assert "WaitStandby started: waiting: GPS fix type None, need 3" in texts[0] or texts[0].startswith(
        "WaitStandby started")
    assert "UploadMission done: uploaded and verified 13 items" in texts
    assert "command DO_SET_MODE GUIDED" in texts and "DO_SET_MODE -> ACCEPTED" in texts
    assert any(t.startswith("EMERGENCY battery_low") for t in texts) and "BatteryLow fired: " in " ".join(texts)
    assert kinds[-1] == "result" and texts[-1].startswith("aborted: battery_low")
    assert not any(t.startswith("LinkLost") for t in texts)  # conditions that found nothing are no events
    times = [e["t"] for e in out["events"]]
    assert times == sorted(times)
    assert main(["replay", str(log)]) == 0
    text = capsys.readouterr().out
    assert "emergency EMERGENCY battery_low" in text and text.splitlines()[0].startswith("Campus do Vale survey")
    # and the tree at the last tick, from the same log
    assert main(["render", str(ROOT / "missions" / "survey.yaml"), "-o", str(tmp_path / "at.dot"),
                 "--at", str(log)]) == 0
    dot = (tmp_path / "at.dot").read_text()
    assert "guard: battery_low" in dot and "[SUCCESS]" in dot


def test_tlog_holds_both_directions_and_mavlogdump_reads_it(make_sim, tmp_path):
    from executive.mavlink.mavutil_v2 import mavutil
    sim = make_sim(speedup=20, gps_delay_s=20, prearm_s=5)
    tlog = tmp_path / "flight.tlog"
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                           "--connect", sim_url(sim), "--tlog", str(tlog), "-q"], capture_output=True, text=True,
                          timeout=110, cwd=ROOT)
    sim.stop()
    assert proc.returncode == 0, proc.stderr
    conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    kinds: dict[tuple[int, str], int] = {}
    stamps = []
    while (msg := conn.recv_match()) is not None:
        key = (msg.get_srcComponent(), msg.get_type())
        kinds[key] = kinds.get(key, 0) + 1
        stamps.append(msg._timestamp)
    assert kinds[(191, "HEARTBEAT")] > 3 and kinds[(1, "HEARTBEAT")] > 3  # ours and the autopilot's
    assert kinds[(191, "MISSION_ITEM_INT")] == 13 and kinds[(191, "MISSION_COUNT")] == 1
    assert kinds[(1, "MISSION_ACK")] >= 1 and kinds[(1, "GLOBAL_POSITION_INT")] > 10
    assert stamps == sorted(stamps) and abs(stamps[-1] - __import__("time").time()) < 300
    dump = subprocess.run([sys.executable, str(Path(sys.executable).parent / "mavlogdump.py"), "--types",
                           "MISSION_COUNT", str(tlog)], capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0 and "MISSION_COUNT {target_system : 1" in dump.stdout


def test_watch_draws_on_a_terminal_and_stays_out_of_a_pipe(make_sim, tmp_path):
    import os
    import pty
    import threading
    args = [sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"), "--watch"]
    sim = make_sim(speedup=40)  # the pipe's flight only has to end: as fast as the simulator goes
    piped = subprocess.run(args + ["--connect", sim_url(sim)], capture_output=True, text=True, timeout=110, cwd=ROOT)
    sim.stop()
    assert piped.returncode == 0 and "\x1b[2J" not in piped.stdout and "needs a terminal" in piped.stderr
    sim = make_sim(speedup=20, gps_delay_s=20, prearm_s=5)
    master, slave = pty.openpty()
    chunks: list[bytes] = []

    def read():
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:
                return
            if not data:
                return
            chunks.append(data)
    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    proc = subprocess.run(args + ["--connect", sim_url(sim)], stdout=slave, stderr=subprocess.PIPE, timeout=110,
                          cwd=ROOT)
    sim.stop()
    os.close(slave)
    reader.join(5)
    os.close(master)
    screen = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 0
    frames = screen.count("\x1b[2J")
    ticks = 10 * 12  # a ~10 s flight at 10 Hz, and the early wakes
    assert 5 < frames < ticks  # redrawn on changes, not on every tick
    assert "MonitorMission" in screen and "PoIs 10/10" in screen and "mode AUTO | ARMED" in screen
    assert proc.stderr.count(b" INFO ") <= 2  # past the connection, the view says what the INFO lines would


def test_resume_after_a_battery_rtl_flies_only_the_pois_left_on_a_new_pack(make_sim, tmp_path):
    import struct
    code, first, _, _ = fly(make_sim, tmp_path, faults=["battery:20@100"], log="first.jsonl")
    assert code == 1 and first["emergency"] == "battery_low" and 0 < first["pois_reached"] < 10, first
    done = first["pois_done"]
    assert done == list(range(1, len(done) + 1))  # the route flies the PoIs in their order
    code, second, trace, err = fly(make_sim, tmp_path, args=["--resume", str(tmp_path / "first.jsonl")],
                                   log="second.jsonl")
    assert code == 0 and second["result"] == "completed", (second, err[-2000:])
    assert second["pois_total"] == second["pois_reached"] == 10 - len(done)
    assert second["pois_done"] == list(range(1, 11)) and second["resumed_from"].endswith("first.jsonl")
    assert f"PoIs 1-{len(done)} reached; flying the {10 - len(done)} of 10 left: {len(done) + 1}-10" in err, err
    assert sorted(second["route"]["order"]) == list(range(len(done) + 1, 11))  # numbered as in the file
    # What went up is exactly the PoIs left: every waypoint of the upload is one of them, and all of them are.
    raw = (ROOT / "missions" / "path.poi").read_bytes()
    pois = [struct.unpack_from("<dd", raw, 16 * i) for i in range(len(raw) // 16)]
    sent = {(round(r["fields"]["x"] / 1e7, 6), round(r["fields"]["y"] / 1e7, 6)) for r in trace
            if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT" and r["fields"]["command"] == 16
            and r["fields"]["seq"] > 0}  # seq 0: ArduPilot's home
    assert sent == {(round(lat, 6), round(lon, 6)) for lat, lon in pois[len(done):]}
    # And a third resume, from the second flight, has nothing left to fly.
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                           "--resume", str(tmp_path / "second.jsonl"), "--json"], capture_output=True, text=True,
                          timeout=60, cwd=ROOT)
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert proc.returncode == 0 and "nothing left to fly" in summary["reason"], summary


def test_resume_refuses_a_log_of_other_pois(tmp_path):
    import yaml
    log = tmp_path / "other.jsonl"
    log.write_text(json.dumps({"t": 0, "tick": 0, "header": {"mission": "Campus do Vale survey",
                                                            "pois_digest": "0123456789abcdef"}}) + "\n")
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                           "--resume", str(log)], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and "the flight's PoIs are not Campus do Vale survey's PoIs now" in proc.stderr
    doc = yaml.safe_load((ROOT / "missions" / "inspect.yaml").read_text())
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "inspect.yaml"),
                           "--resume", str(log)], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and f"a flight of mission 'Campus do Vale survey', not {doc['name']!r}" in proc.stderr
    log.write_text("not json\n{}\n")
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                           "--resume", str(log)], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and f"{log}:1: not a JSON line of a bt-exec --log file" in proc.stderr


def test_a_survey_grid_flies_its_points_in_order_and_triggers_the_camera_by_distance(make_sim, tmp_path):
    code, summary, trace, err = fly(make_sim, tmp_path, mission="grid.yaml")
    assert code == 0 and summary["result"] == "completed", (summary, err[-2000:])
    assert summary["pois_reached"] == summary["pois_total"] == 28 and summary["route"]["method"] == "as-given"
    items = [r["fields"] for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"]
    assert [round(i["param1"], 1) for i in items if i["command"] == 206] == [12.0, 0.0]
    reached = [e["seq"] for e in events(trace, "item_reached")]
    assert reached == sorted(reached)  # the grid's order, never re-planned
