"""A fleet campaign's world flown on real autopilots (executive.campaign.sitl_fleet): three ArduCopter SITL, one
losing its battery (forced to read 20 % through its second port at 100 s of the world's time, 55 s after the
release) and another losing its executive (kill -9) 40 s after the release, its share not flown yet (at 90 s a
fast machine had flown it all), what neither reached flown by the third, the killed one's share reported
possibly flown twice (executive.fleet.silent: its autopilot flies its route on). Every PoI is accounted for, the
survivor lands at its own home, and every autopilot, the one whose executive was killed too, is disarmed at the
end by its own HEARTBEAT.

Homes 40 m apart (the simulator's 8 m put the three on one level at the release, the watch holding charlie when it
was killed: it hovered in BRAKE to the end). CI time: six of the survey's PoIs within 260 m of home at speed-up 10,
both drop-outs in one mission."""

from __future__ import annotations

import json
import struct

import pytest

from executive.campaign.fleet_world import FleetFault, FleetWorld
from executive.fleet.simulated import simulated_homes
from tests.conftest import ROOT
from tests.sitl.conftest import ARDUCOPTER, HOME, NO_ARDUCOPTER, SITL_DIR

pytestmark = [pytest.mark.slow, pytest.mark.skipif(not ARDUCOPTER.exists(), reason=NO_ARDUCOPTER)]

NAMES = ("alpha", "bravo", "charlie")


def world() -> FleetWorld:
    raw = (ROOT / "missions" / "path.poi").read_bytes()
    pois = [struct.unpack_from("<dd", raw, 16 * i) for i in (0, 1, 2, 7, 8, 9)]
    doc = {"name": "SITL fleet world", "mission": str(ROOT / "missions" / "survey.yaml"),
           "vehicles": [{"name": n, "connection": "tcp:127.0.0.1:5760", "sysid": k + 1, "home": list(h)}
                        for k, (n, h) in enumerate(zip(NAMES, simulated_homes(3, HOME, spacing_m=40)))],
           "work": [{"lat": lat, "lon": lon} for lat, lon in pois],
           "allocation": {"objective": "makespan", "time_limit_s": 1},
           "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10}
    return FleetWorld(34, 1, doc, dict.fromkeys(NAMES, "ardupilot"), {"bravo": ["battery:20@100", "push:300@105"]},
                      [FleetFault("executive_killed", 40, "charlie")])


@pytest.mark.timeout(420)
def test_a_world_with_two_dropouts_flies_on_three_arducopters(tmp_path):
    from executive.campaign.sitl_fleet import FAULTS_LOG, SitlFleetTarget
    run = tmp_path / "run"
    s = SitlFleetTarget(arducopter_folder=str(SITL_DIR)).fly_fleet(world(), run, 1800)
    assert s.get("pois_total") == 6, s
    for name in ("coordinator.jsonl", "coordinator.json", "executives.json", "summary.json", "fleet.yaml"):
        assert (run / name).exists(), name
    fleet_file = (run / "fleet-sitl.yaml").read_text()
    assert "5760" not in fleet_file and (run / "world.json").exists()  # each vehicle's connection is its own SITL's
    events = [json.loads(line) for line in (run / FAULTS_LOG).read_text().splitlines()]
    kinds = [e["event"] for e in events]
    assert kinds[0] == "sitl_started" and events[0]["gps_used"] == [True] * 3, events[0]
    assert [e["sysid"] for e in events[0]["vehicles"]] == [1, 2, 3]
    (battery,) = [e for e in events if e["event"] == "battery"]
    assert battery["vehicle"] == "bravo" and battery["used_mah"] > 0, battery  # in the air: charge was used
    assert {"event": "skipped", "vehicle": "bravo", "fault": "push:300@105",
            "why": "nothing outside SITL moves the vehicle"} in events
    (killed,) = [e for e in events if e["event"] in ("executive_killed", "not_caused")]
    assert killed["event"] == "executive_killed" and killed["vehicle"] == "charlie", killed
    (end,) = [e for e in events if e["event"] == "autopilots_at_end"]
    assert [w.get("armed") for w in end["vehicles"]] == [False] * 3, end  # charlie's flew its mission alone, down
    charlie = end["vehicles"][2]
    assert (run / "charlie.autopilot.tlog").stat().st_size > 0
    # its autopilot, its executive dead, went on through its mission's items
    assert any(r["fleet_s"] > killed["fleet_s"] for r in charlie["reached"]), (killed, charlie)

    by_name = {v["name"]: v for v in s["vehicles"]}
    assert by_name["bravo"]["state"] == "dropped_out" and "battery" in by_name["bravo"]["reason"], by_name["bravo"]
    assert by_name["charlie"]["state"] == "dropped_out" and by_name["charlie"]["exit_code"] == -1, by_name["charlie"]
    assert by_name["alpha"]["exit_code"] == 0 and by_name["alpha"]["landed_at"] == "home", by_name["alpha"]
    assert {r["dropped"] for r in s["reallocations"]} == {"bravo", "charlie"}, s["reallocations"]
    # charlie unheard (killed, no emergency): presumed flying its route on; what the others took of it is
    # reported possibly flown twice, bravo's (its emergency in charge: heard) not. (Killed while the coordinator
    # held it, charlie hovers in BRAKE: presumed hovering, nothing possibly flown twice.)
    twice = {r["dropped"]: r["possibly_twice"] for r in s["reallocations"]}
    coordinator = [json.loads(line) for line in (run / "coordinator.jsonl").read_text().splitlines()]
    dropout = next(e for e in coordinator if e["kind"] == "dropout" and e["vehicle"] == "charlie")
    dropped = dropout["time"]
    holds = [e["kind"] for e in coordinator if e.get("vehicle") == "charlie" and e["kind"] in ("pause", "resume")
             and e["time"] < dropped]
    assert twice["bravo"] == [] and {p["poi"] for p in twice["charlie"]} <= set(dropout["left"]), (twice, dropout)
    assert bool(twice["charlie"]) == (holds[-1:] != ["pause"]), (twice, holds)
    for p in s["pois"]:  # each flown once, or uncovered with the reason
        assert p["times_flown"] == 1 or (p["times_flown"] == 0 and p["uncovered"]), p
    assert s["exit_code"] == 1
