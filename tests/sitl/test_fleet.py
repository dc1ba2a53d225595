"""Several real autopilots side by side (executive.sitl.fleet), as a fleet's vehicles fly (issue 33): three
ArduCopter SITL (``-I 0/1/2``, SYSID_THISMAV 1/2/3) and a PX4 SITL at once, each its own system id at its own
home; and one vehicle's battery forced low in flight through its own second port, the executive's battery
emergency then taking that vehicle only."""

from __future__ import annotations

import itertools
import time

import pytest

from executive.mavlink.link import MavlinkLink
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.mavutil_v2 import mavutil
from executive.mission.geodesy import distance_m
from executive.sitl.fleet import start_fleet, stop_fleet
from executive.sitl.ground_station import GroundStation
from tests.sitl.conftest import ARDUCOPTER, HOME, NO_ARDUCOPTER, NO_PX4, PX4_DIR, PX4_LAUNCHER, SITL_DIR, SPEEDUP
from tests.sitl.test_flights import _wait_mission_item

pytestmark = pytest.mark.skipif(not (ARDUCOPTER.exists() and PX4_LAUNCHER.exists()),
                                reason=f"{NO_ARDUCOPTER}; or {NO_PX4}")


# Several autopilots and their executives at once load the machine as one does not: at speed-up 10 PX4's mission
# protocol timeout (simulated time) is half a wall second, and an executive slowed by the others then answered
# late enough for PX4 to drop the upload ("Operation timeout", seen twice on a loaded machine).
FLEET_SPEEDUP = SPEEDUP / 2


@pytest.fixture
def fleet(tmp_path):
    started = []

    def make(kinds, **kw):
        vehicles = start_fleet(tmp_path, kinds, HOME, FLEET_SPEEDUP, arducopter_folder=SITL_DIR, px4_folder=PX4_DIR,
                               **kw)
        started.extend(vehicles)
        return vehicles

    yield make
    stop_fleet(started)


def _wait(cond, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.timeout(180)
def test_three_arducopters_and_a_px4_side_by_side_each_its_own_system_at_its_own_home(fleet):
    vehicles = fleet(["arducopter", "arducopter", "arducopter", "px4"])
    assert [v.kind for v in vehicles] == ["arducopter"] * 3 + ["px4"]
    assert [v.instance for v in vehicles[:3]] == [0, 1, 2]
    sysids = [v.sysid for v in vehicles]
    assert len(set(sysids)) == 4
    assert vehicles[3].sysid == vehicles[3].instance + 1  # PX4's own rule: instance 3 where another PX4 has not it
    if vehicles[3].sysid not in (1, 2, 3):
        assert sysids[:3] == [1, 2, 3]
    links = [MavlinkLink(LinkConfig(url=v.url)) for v in vehicles]
    try:
        for link in links:
            link.open()
        for v, link in zip(vehicles, links):
            assert link.wait_autopilot(30), f"no heartbeat from {v.kind} {v.sysid}"
            assert link.target_system == v.sysid
        # ArduCopter reads 0/0 until its EKF uses the GPS (~40 s simulated)
        assert _wait(lambda: all((link.store.snapshot().lat_deg or 0) != 0 for link in links), 120)
        where = [(link.store.snapshot().lat_deg, link.store.snapshot().lon_deg) for link in links]
    finally:
        for link in links:
            link.close()
    for v, (lat, lon) in zip(vehicles, where):
        assert distance_m(v.home[0], v.home[1], lat, lon) < 3, (v.kind, v.sysid, v.home, lat, lon)
    apart = [distance_m(a[0], a[1], b[0], b[1]) for a, b in itertools.combinations(where, 2)]
    assert min(apart) > 5, apart


@pytest.mark.timeout(300)
def test_one_vehicles_battery_forced_low_through_its_second_port_is_that_vehicles_emergency_only(fleet, tmp_path):
    """An ArduCopter and a PX4 fly five of the survey's PoIs at once; at the ArduCopter's third its pack is made to
    read 20 % (BATT_CAPACITY on its SERIAL1): its executive's battery_low brings it home, the PX4 flies to the end.
    (Five, not the survey's ten: 64 s of CI's half hour before, the same claim.)"""
    from tests.sitl.conftest import short_survey, start_bt_exec, summary_of
    vehicles = fleet(["px4", "arducopter"])
    mission = short_survey(tmp_path, 5)
    logs = [tmp_path / f"flight-{k}.jsonl" for k in (1, 2)]
    procs = [start_bt_exec("run", str(mission), "--connect", v.url, "--json",
                           "--log", str(log)) for v, log in zip(vehicles, logs)]
    gcs = GroundStation(vehicles[1].gcs_url)
    try:
        assert gcs.target == (vehicles[1].sysid, 1)
        capacity = gcs.get_param("BATT_CAPACITY")
        _wait_mission_item(logs[1], 2 + 2, procs[1])
        forced = gcs.force_battery_low(20)
        assert forced["BATT_CAPACITY"] < capacity
        rtl = mavutil.mode_mapping_byname(mavutil.mavlink.MAV_TYPE_QUADROTOR)["RTL"]
        assert gcs.recv("HEARTBEAT", 30, lambda m: m.custom_mode == rtl) is not None, "no RTL"
        gcs.set_param("BATT_CAPACITY", capacity)  # the way home would drain the shrunk pack past critical too
        results = [summary_of(p, timeout=240) for p in procs]
    finally:
        gcs.close()
        for p in procs:
            if p.poll() is None:
                p.kill()
    (c1, s1, e1), (c2, s2, e2) = results
    assert c2 == 1 and s2["emergency"] == "battery_low", f"{s2}\n{e2[-3000:]}"
    assert s2["pois_reached"] < s2["pois_total"]
    assert c1 == 0 and s1["emergency"] is None, f"{s1}\n{e1[-3000:]}"
    assert s1["pois_reached"] == s1["pois_total"] == 5
