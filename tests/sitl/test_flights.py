"""Whole flights of the executive against real autopilots (ArduCopter SITL, PX4 SITL), with default settings."""

from __future__ import annotations

import json

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.mission.geodesy import distance_m
from tests.conftest import ROOT
from tests.sitl.conftest import HOME, Px4, bt_exec

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]


def flight_log(path):
    """(telemetry of the last line that had each field, the ordered MISSION_ITEM_REACHED seqs)."""
    last: dict = {}
    with open(path) as lines:
        for line in lines:
            last.update(json.loads(line).get("telemetry", {}))
    return last, tuple(last.get("mission_reached", ()))


def _telemetry(path):
    """Each flight-log line's telemetry (the fields that changed)."""
    with open(path) as lines:
        return [t for t in (json.loads(line).get("telemetry") for line in lines) if t]


def fly(autopilot, tmp_path, mission="survey.yaml", *extra, relay=None):
    log = tmp_path / "flight.jsonl"
    url = relay.url if relay else autopilot.url
    code, summary, err = bt_exec("run", str(ROOT / "missions" / mission), "--connect", url, "--json",
                                 "--log", str(log), *extra)
    return code, summary, err, log


# PoI waypoints: ArduCopter keeps seq 0 for home (home, take-off, PoIs from seq 2); PX4 has no home slot.
def first_poi_seq(autopilot) -> int:
    return 2 if autopilot.kind == "arducopter" else 1


ACTING = ("COMMAND_LONG", "COMMAND_INT", "SET_MODE", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_SET_CURRENT",
          "MISSION_CLEAR_ALL")


def acting(relay, after):
    """What the executive tried to send that acts on the vehicle (stream requests are telemetry set-up)."""
    return [m for m in relay.messages(after=after, kinds=ACTING)
            if not (m.get_type() == "COMMAND_LONG" and m.command in (511, 512))]


def test_inspect_takes_its_photos_the_autopilots_way(autopilot, tmp_path):
    relay = autopilot.relay()
    try:
        code, summary, err, log = fly(autopilot, tmp_path, "inspect.yaml", relay=relay)
    finally:
        relay.close()
    assert code == 0, f"{summary}\n{err[-3000:]}"
    assert summary["pois_reached"] == summary["pois_total"] == 4
    items = relay.messages(kinds=("MISSION_ITEM_INT",), delivered_only=True)
    if autopilot.kind == "arducopter":  # MAV_CMD_DO_DIGICAM_CONTROL, shoot (IMAGE_START_CAPTURE is refused)
        photos = {m.seq for m in items if m.command == 203 and m.x == 1}
        assert not any(m.command == 2000 for m in items)
    else:  # PX4's camera command, MAV_CMD_IMAGE_START_CAPTURE of one image
        photos = {m.seq for m in items if m.command == 2000 and m.param3 == 1}
        assert not any(m.command == 203 for m in items)
    assert len(photos) == 4
    telemetry, _reached = flight_log(log)
    assert telemetry["armed"] is False


def _drain_battery_to(gcs, autopilot, pct: float) -> None:
    """Make the autopilot's own battery reading go down to ``pct`` %, as a ground station can: ArduPilot's
    BATT_CAPACITY shrunk to what was used, PX4's SIM_BAT_MIN_PCT lowered (GroundStation.force_battery_low)."""
    gcs.force_battery_low(pct)


def _wait_mission_item(log, seq: int, proc, timeout=120) -> None:
    """Until the executive's own log shows MISSION_CURRENT at ``seq`` or beyond (its API link: a test's
    second link may miss messages under load), or the flight ended; then say what the executive said."""
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end and proc.poll() is None:
        if log.exists():
            for line in log.read_text().splitlines():
                current = json.loads(line).get("telemetry", {}).get("mission_current_seq")
                if current is not None and current >= seq:
                    return
        time.sleep(0.2)
    if proc.poll() is None:
        proc.kill()
    raise AssertionError(f"never at item {seq}\n{proc.communicate(timeout=10)[1][-3000:]}")


def _battery_emergency(autopilot, ground_station, log, pct, lands_home, mission=ROOT / "missions" / "survey.yaml",
                       at_poi=6):
    """The survey flown until its PoI ``at_poi`` (the 6th: its far end), the battery drained to ``pct`` % there;
    the run's outcome."""
    from tests.sitl.conftest import start_bt_exec, summary_of
    proc = start_bt_exec("run", str(mission), "--connect", autopilot.url, "--json", "--log", str(log))
    gcs = ground_station(autopilot)
    _wait_mission_item(log, first_poi_seq(autopilot) + at_poi - 1, proc)
    capacity = gcs.get_param("BATT_CAPACITY") if autopilot.kind == "arducopter" else None
    _drain_battery_to(gcs, autopilot, pct)
    if lands_home and autopilot.kind == "arducopter":
        # With the pack shrunk to what was used, the way home drains it past critical too (and
        # the executive rightly lands); once the RTL is under way give the capacity back.
        rtl = mavutil.mode_mapping_byname(mavutil.mavlink.MAV_TYPE_QUADROTOR)["RTL"]
        assert gcs.recv("HEARTBEAT", 30, lambda m: m.custom_mode == rtl) is not None, "no RTL"
        gcs.set_param("BATT_CAPACITY", capacity)
    return (*summary_of(proc), gcs)


def _landed(autopilot, log, lands_home):
    telemetry, _ = flight_log(log)
    assert telemetry["armed"] is False
    away = distance_m(HOME[0], HOME[1], telemetry["lat_deg"], telemetry["lon_deg"])
    assert (away < 5) if lands_home else (away > 100), away
    if autopilot.kind == "arducopter":  # PX4 shows LOITER or MISSION once it has disarmed
        assert telemetry["mode"] == ("RTL" if lands_home else "LAND")


def test_battery_critical_lands_where_it_is(autopilot, ground_station, tmp_path):
    log = tmp_path / "flight.jsonl"
    code, summary, err, _ = _battery_emergency(autopilot, ground_station, log, 5, lands_home=False)
    assert code == 1 and summary["emergency"] == "battery_critical", f"{summary}\n{err[-3000:]}"
    _landed(autopilot, log, lands_home=False)


def test_battery_low_returns_home_and_a_new_pack_resumes_the_kml_survey(autopilot, ground_station, tmp_path):
    """Six of the survey's PoIs as Google Earth saves them (KML); battery low at the fourth: home. Then a pack swap
    (the autopilot restarted, as it is when its power goes) and --resume: only the PoIs left are flown. (Six, not
    ten: the same claim in 20 s less of CI's half hour on each autopilot.) With return_altitude_m 55 the way home
    climbs from the survey's 40 m to 55 m first (RTL_ALT 5500 cm, PX4 RTL_RETURN_ALT 55 m, set before arming)."""
    import struct

    import yaml

    from tests.sitl.conftest import Sitl
    raw = (ROOT / "missions" / "path.poi").read_bytes()
    pois = [struct.unpack_from("<dd", raw, 16 * i) for i in range(6)]
    (tmp_path / "survey.kml").write_text(
        '<?xml version="1.0" encoding="UTF-8"?>\n<kml xmlns="http://www.opengis.net/kml/2.2"><Document>\n'
        + "".join(f"<Placemark><name>PoI {n}</name><Point><coordinates>{lon},{lat},0</coordinates></Point>"
                  f"</Placemark>\n" for n, (lat, lon) in enumerate(pois, start=1)) + "</Document></kml>\n")
    doc = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    doc.update(tree=str(ROOT / "trees" / "survey.yaml"), pois={"file": "survey.kml"})
    doc["parameters"]["return_altitude_m"] = 55
    mission = tmp_path / "survey-kml.yaml"
    mission.write_text(yaml.safe_dump(doc))
    first_log = tmp_path / "first.jsonl"
    code, first, err, gcs = _battery_emergency(autopilot, ground_station, first_log, 20, lands_home=True,
                                               mission=mission, at_poi=4)
    assert code == 1 and first["emergency"] == "battery_low", f"{first}\n{err[-3000:]}"
    _landed(autopilot, first_log, lands_home=True)
    highest = max(t["alt_rel_m"] for t in _telemetry(first_log) if t.get("alt_rel_m") is not None)
    assert 53 < highest < 58, highest  # only the way home flies above the survey's 40 m
    done = first["pois_done"]
    assert 0 < len(done) < 6, first  # in the planned route's order (1, 5, 6, ... for these six)
    gcs.close()
    autopilot.stop()  # the pack swap: a fresh vehicle, full battery
    (tmp_path / "after-the-swap").mkdir()
    fresh = (Sitl if autopilot.kind == "arducopter" else Px4)(tmp_path / "after-the-swap")
    try:
        code, second, err = bt_exec("run", str(mission), "--connect", fresh.url, "--json",
                                    "--log", str(tmp_path / "second.jsonl"), "--resume", str(first_log))
    finally:
        fresh.stop()
    assert code == 0 and second["result"] == "completed", f"{second}\n{err[-3000:]}"
    assert second["pois_total"] == second["pois_reached"] == 6 - len(done)
    assert second["pois_done"] == list(range(1, 7)) and second["resumed_from"] == str(first_log)
    assert f"flying the {6 - len(done)} of 6 left: " in err, err[-3000:]


def _survey_under_way(autopilot, ground_station, tmp_path, at_item=None):
    """The survey flying through a tapped relay, a ground station on its second link, at item ``at_item``."""
    from tests.sitl.conftest import start_bt_exec
    relay = autopilot.relay()
    log = tmp_path / "flight.jsonl"
    proc = start_bt_exec("run", str(ROOT / "missions" / "survey.yaml"), "--connect", relay.url,
                         "--json", "--log", str(log))
    gcs = ground_station(autopilot)
    _wait_mission_item(log, at_item if at_item is not None else first_poi_seq(autopilot) + 3, proc)
    return relay, proc, gcs, log


def test_pilot_takes_over_and_the_executive_sends_nothing_more(autopilot, ground_station, tmp_path):
    import time

    from tests.sitl.conftest import summary_of
    relay, proc, gcs, log = _survey_under_way(autopilot, ground_station, tmp_path)
    try:
        taken = time.monotonic()
        assert gcs.set_mode("LOITER") == 0
        if autopilot.kind == "arducopter":
            gcs.hold_sticks(8)  # the pilot flies; the executive watches and commands nothing
        else:
            time.sleep(8)  # PX4's AUTO.LOITER holds by itself
        if proc.poll() is not None:
            code, summary, err = summary_of(proc)
            raise AssertionError(f"bt-exec ended (exit {code}) while the pilot flew: {summary}\n{err[-4000:]}")
        gcs.set_mode("LAND")
        code, summary, err = summary_of(proc)
    finally:
        relay.close()
    assert code == 1 and summary["emergency"] == "pilot_override", f"{summary}\n{err[-3000:]}"
    after = acting(relay, taken + 0.5)
    assert after == [], [m.to_dict() for m in after]
    assert "status:" in err  # it kept the operator informed while it watched
    telemetry, _ = flight_log(log)
    assert telemetry["armed"] is False


@pytest.mark.parametrize("autopilot, stall_s", [("arducopter", 6), ("px4", 4)], indirect=["autopilot"])
def test_link_outage_mid_flight_resynchronises_without_rearm_or_reupload(autopilot, tmp_path, stall_s):
    # PX4 at speed-up 10 flies the whole survey in about 25 s of wall time: a shorter outage.
    import time

    from tests.sitl.conftest import start_bt_exec, summary_of
    relay = autopilot.relay()
    log = tmp_path / "flight.jsonl"
    proc = start_bt_exec("run", str(ROOT / "missions" / "survey.yaml"), "--connect", relay.url, "--json",
                         "--log", str(log))
    try:
        _wait_mission_item(log, first_poi_seq(autopilot) + 3, proc)
        stalled_at = time.monotonic()
        relay.stall(stall_s)
        code, summary, err = summary_of(proc)
    finally:
        relay.close()
    assert code == 0, f"{summary}\n{err[-3000:]}"
    assert summary["link_outages"] >= 1
    assert summary["pois_reached"] == 10  # rebuilt from MISSION_CURRENT; PoIs passed unseen are listed
    uploads = [m for m in relay.messages(kinds=("MISSION_COUNT",)) if m.mission_type == 0]
    assert len(uploads) == 1
    late = [m for m in relay.messages(after=stalled_at, kinds=("COMMAND_LONG", "MISSION_COUNT"))
            if m.get_type() == "MISSION_COUNT" or m.command in (400, 300)]  # ARM_DISARM, MISSION_START
    assert late == [], [m.to_dict() for m in late]


def test_gps_lost_in_auto_arducopter_lands_and_the_executive_yields(arducopter, ground_station, tmp_path):
    import time

    from tests.sitl.conftest import summary_of
    relay, proc, gcs, log = _survey_under_way(arducopter, ground_station, tmp_path, at_item=5)
    try:
        assert gcs.set_param("SIM_GPS_DISABLE", 1) == 1
        lost = time.monotonic()
        code, summary, err = summary_of(proc)
    finally:
        relay.close()
    assert code == 1 and summary["emergency"] == "pilot_override", f"{summary}\n{err[-3000:]}"
    assert "LAND" in summary["reason"]
    telemetry, _ = flight_log(log)
    assert telemetry["armed"] is False
    landing = [m for m in relay.messages(after=lost + 3, kinds=("COMMAND_LONG", "SET_MODE", "MISSION_COUNT"))
               if not (m.get_type() == "COMMAND_LONG" and m.command in (511, 512))]
    assert landing == [], [m.to_dict() for m in landing]


def test_arducopters_own_battery_failsafe_takes_over_and_the_executive_yields(arducopter, ground_station,
                                                                              tmp_path):
    import time

    from tests.sitl.conftest import summary_of
    relay, proc, gcs, log = _survey_under_way(arducopter, ground_station, tmp_path, at_item=5)
    try:
        gcs.request_stream(147, 4)  # BATTERY_STATUS
        status = gcs.recv("BATTERY_STATUS", 10, lambda m: m.current_consumed > 0)
        assert gcs.set_param("BATT_FS_LOW_ACT", 2) == 2
        capacity = gcs.get_param("BATT_CAPACITY")
        assert gcs.set_param("BATT_LOW_MAH", capacity - status.current_consumed + 50) is not None
        crossed = time.monotonic()
        code, summary, err = summary_of(proc)
    finally:
        relay.close()
    assert code == 1 and summary["emergency"] == "pilot_override", f"{summary}\n{err[-3000:]}"
    assert "Battery Failsafe" in summary["reason"] and summary["emergencies"] == ["pilot_override"]
    telemetry, _ = flight_log(log)
    assert telemetry["armed"] is False and telemetry["mode"] == "RTL"
    assert distance_m(HOME[0], HOME[1], telemetry["lat_deg"], telemetry["lon_deg"]) < 5
    acting = [m for m in relay.messages(after=crossed + 1, kinds=("COMMAND_LONG", "SET_MODE", "MISSION_COUNT"))
              if not (m.get_type() == "COMMAND_LONG" and m.command in (511, 512))]
    assert acting == [], [m.to_dict() for m in acting]


def _own_mission(tmp_path, end):
    """A WPL of our own near SITL's home that ends on a waypoint (no RTL, no LAND), flown as it is."""
    lat, lon, alt = HOME
    rows = [(16, 0, 0, 0, lat, lon, alt), (22, 3, 0, 0, lat, lon, 15), (16, 3, 0, 0, lat + 0.0008, lon, 15),
            (178, 2, 1, 5, 0, 0, 0), (16, 3, 0, 0, lat + 0.0008, lon + 0.0009, 15)]
    (tmp_path / "own.waypoints").write_text("QGC WPL 110\n" + "".join(
        f"{i}\t{int(i == 0)}\t{frame}\t{cmd}\t{p1}\t{p2}\t0\t0\t{la}\t{lo}\t{a}\t1\n"
        for i, (cmd, frame, p1, p2, la, lo, a) in enumerate(rows)))
    mission = tmp_path / "own.yaml"
    mission.write_text(f"name: own items\ntree: {ROOT / 'trees' / 'survey.yaml'}\n"
                       f"pois: {{file: own.waypoints, use: mission}}\n"
                       f"parameters: {{altitude_m: 15, end: {end}, max_distance_m: 800, max_altitude_m: 120}}\n")
    return mission, (lat + 0.0008, lon + 0.0009)


@pytest.mark.parametrize("end", ["rtl", "land"])
def test_a_mission_file_that_ends_on_a_waypoint_is_brought_down_as_end_says(autopilot, tmp_path, end):
    mission, last = _own_mission(tmp_path, end)
    code, summary, err, log = fly(autopilot, tmp_path, str(mission))
    assert code == 0, f"{summary}\n{err[-3000:]}"
    assert summary["result"] == "completed" and summary["pois_reached"] == summary["pois_total"] == 2
    assert "EMERGENCY" not in err
    telemetry, _ = flight_log(log)
    assert telemetry["armed"] is False
    where = (telemetry["lat_deg"], telemetry["lon_deg"])
    if end == "rtl":
        assert distance_m(HOME[0], HOME[1], *where) < 5
    else:
        assert distance_m(*last, *where) < 10  # landed where the mission left it


def test_a_survey_grid_over_a_kml_field_flies_its_transects_and_triggers_the_camera_by_distance(autopilot, tmp_path):
    """missions/grid.yaml's survey over a KML field of 60 by 45 m: 3 transects (half grid.yaml's own flight)."""
    import yaml
    (tmp_path / "field.kml").write_text(
        '<kml xmlns="http://www.opengis.net/kml/2.2"><Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>'
        "-51.11950,-30.07240 -51.11888,-30.07240 -51.11888,-30.07280 -51.11950,-30.07280 -51.11950,-30.07240"
        "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark></kml>\n")
    doc = yaml.safe_load((ROOT / "missions" / "grid.yaml").read_text())
    doc["tree"] = str(ROOT / "trees" / "survey.yaml")
    mission = tmp_path / "grid.yaml"
    mission.write_text(yaml.safe_dump(doc))
    relay = autopilot.relay()
    try:
        code, summary, err = bt_exec("run", str(mission), "--connect", relay.url, "--json",
                                     "--log", str(tmp_path / "flight.jsonl"))
    finally:
        relay.close()
    assert code == 0, f"{summary}\n{err[-3000:]}"
    assert summary["result"] == "completed" and summary["pois_reached"] == summary["pois_total"] == 12  # 3 transects
    assert summary["route"]["method"] == "as-given"  # the grid's order is the flight's
    items = relay.messages(kinds=("MISSION_ITEM_INT",), delivered_only=True)
    triggers = sorted({(m.seq, round(m.param1, 3)) for m in items if m.command == 206})
    assert [t for _, t in triggers] == [12.0, 0.0], triggers  # on at the first point, off after the last
    telemetry, _ = flight_log(tmp_path / "flight.jsonl")
    assert telemetry["armed"] is False
    assert distance_m(HOME[0], HOME[1], telemetry["lat_deg"], telemetry["lon_deg"]) < 5


FENCED = """name: fenced with a rally point
tree: {tree}
pois: [[-30.0722, -51.1185], [-30.0740, -51.1175]]
fence:
  zones:
    - inclusion: [[-30.0670, -51.1260], [-30.0770, -51.1260], [-30.0770, -51.1130], [-30.0670, -51.1130]]
    - exclusion: {{center: [-30.0722, -51.1193], radius_m: 25}}
rally:
  - [-30.0742, -51.1175, 20]
parameters: {{altitude_m: 25, end: rtl, max_distance_m: 800, max_altitude_m: 120}}
"""


def test_fence_zones_and_a_rally_point_go_up_verified_and_the_rtl_lands_at_the_rally_point(autopilot, tmp_path):
    """The route goes round the exclusion circle that lies between home and the first PoI (neither the
    executive's guard nor the autopilot's fence fires). The fence and rally point read back as each autopilot
    keeps them; on each the mission's closing RTL ends at the rally point, 22 m from the last PoI and 330 m from
    home (ArduCopter: RALLY_INCL_HOME; PX4: RTL_TYPE 0, the closest of home and the rally points, sent in frame 3,
    the one of its RTL's two frames a rally point of ours takes)."""
    mission = tmp_path / "fenced.yaml"
    mission.write_text(FENCED.format(tree=ROOT / "trees" / "survey.yaml"))
    code, summary, err = bt_exec("run", str(mission), "--connect", autopilot.url, "--json")
    assert code == 0 and summary["result"] == "completed", f"{summary}\n{err[-3000:]}"
    assert summary["route"]["detour_points"] >= 2, summary["route"]
    uploaded = summary["fence"]["uploaded"]
    assert uploaded["fence"] == "5 uploaded and verified", uploaded
    assert uploaded["rally points"] == "1 uploaded and verified", uploaded
    # Measured from the flight's home: PX4, disarmed and landed, moves its home to where it stands (HomePosition::
    # update(COM_HOME_EN, !armed && landed)), and the HOME_POSITION of the rally point came before the end in 2
    # of 5 runs, which read "home" then (executive.tree.runner, _flight_home).
    assert summary["landed_at"] == "rally point 1", summary
    assert summary["emergencies"] == [], summary
