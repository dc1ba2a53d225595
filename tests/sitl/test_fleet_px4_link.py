"""A fleet world's link faults on PX4 SITL (executive.campaign.sitl_fleet with executive.sitl.faults'
UdpFaultRelay): two PX4 SITL split four of the survey's PoIs; bravo's link loses 5 % of its messages both ways
and goes silent for 6 s (past the mission's link_timeout_s of 3) at 60 s of PX4's clock, in the air. (At 27 s,
20 s after the release, it fell once on bravo's upload on the ground, the fleet's upload coming after the release:
the upload timed out and bravo's run ended.)
The relay's outage starts on PX4's own clock, both vehicles fly their shares and land, and the fleet's rules
hold, as a campaign checks them from the run folder. Before the relay, a PX4 in a fleet skipped every link fault
("PX4 SITL in a fleet cannot be made to do outage")."""

from __future__ import annotations

import json
import struct

import pytest
import yaml

from executive.campaign.fleet_world import FleetWorld
from executive.fleet.simulated import simulated_homes
from tests.conftest import ROOT
from tests.sitl.conftest import HOME, NO_PX4, PX4_DIR, PX4_LAUNCHER

pytestmark = [pytest.mark.slow, pytest.mark.skipif(not PX4_LAUNCHER.exists(), reason=NO_PX4)]

NAMES = ("alpha", "bravo")


def world() -> FleetWorld:
    raw = (ROOT / "missions" / "path.poi").read_bytes()
    pois = [struct.unpack_from("<dd", raw, 16 * i) for i in (0, 1, 7, 8)]
    doc = {"name": "PX4 SITL fleet world", "mission": str(ROOT / "missions" / "survey.yaml"),
           "vehicles": [{"name": n, "connection": "udpin:127.0.0.1:14540", "sysid": k + 1, "home": list(h)}
                        for k, (n, h) in enumerate(zip(NAMES, simulated_homes(2, HOME, spacing_m=40)))],
           "work": [{"lat": lat, "lon": lon} for lat, lon in pois],
           "allocation": {"objective": "makespan", "time_limit_s": 1},
           "separation": {"layer_m": 5, "horizontal_m": 15}, "lost_after_s": 10}
    return FleetWorld(34, 2, doc, dict.fromkeys(NAMES, "px4"), {"bravo": ["loss:0.05", "outage:6@60"]}, [])


@pytest.mark.timeout(300)
def test_a_px4_fleets_link_faults_are_caused_and_the_rules_hold(tmp_path):
    from executive.campaign.fleet_invariants import check_fleet
    from executive.campaign.fleet_logs import read_run_folder
    from executive.campaign.sitl_fleet import FAULTS_LOG, SitlFleetTarget
    run = tmp_path / "run"
    w = world()
    s = SitlFleetTarget(px4_folder=str(PX4_DIR)).fly_fleet(w, run, 1200)
    events = [json.loads(line) for line in (run / FAULTS_LOG).read_text().splitlines()]
    assert not [e for e in events if e["event"] == "skipped"], events
    (outage,) = [e for e in events if e["event"] == "outage"]
    assert outage["vehicle"] == "bravo" and outage["seconds"] == 6.0
    assert outage["autopilot_s"] == pytest.approx(60.0, abs=1.5), outage  # on PX4's own clock
    relays = {e["vehicle"]: e for e in events if e["event"] == "relay"}
    assert set(relays) == {"bravo"} and relays["bravo"]["dropped"] > 0 and relays["bravo"]["outage_dropped"] > 0
    written = yaml.safe_load((run / "fleet-sitl.yaml").read_text())
    connections = {v["name"]: v["connection"] for v in written["vehicles"]}
    assert connections["bravo"].startswith("udpout:127.0.0.1:"), connections  # through its relay
    assert connections["alpha"].startswith("udpin:127.0.0.1:1454"), connections  # PX4's own API link
    (end,) = [e for e in events if e["event"] == "autopilots_at_end"]
    assert [v.get("armed") for v in end["vehicles"]] == [False, False], end  # bravo's heard through its relay
    assert s.get("pois_total") == 4 and s["pois_flown"] == 4, s
    check = check_fleet(read_run_folder(run, w))
    decisions = [line for line in (run / "coordinator.jsonl").read_text().splitlines()
                 if '"kind": "dropout"' in line or '"kind": "reallocation"' in line]
    assert [v.as_json() for v in check.violations] == [], (check.measures, decisions)
