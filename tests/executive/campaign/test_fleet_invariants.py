"""The fleet campaign's rules on made-up run folders: each rule broken, and the same mission kept, passes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from executive.campaign.fleet_invariants import (
    check_fleet,
    ends_on_ground,
    every_poi_accounted,
    passed,
    reallocation_in_time,
    separation,
)
from executive.campaign.fleet_logs import read_run_folder
from executive.campaign.fleet_world import FleetFault, FleetWorld
from executive.mavlink.mavutil_v2 import mavutil
from executive.sim.geometry import offset
from tests.executive.campaign.test_invariants import START, Flight

M = mavutil.mavlink
AUTO, LOITER, RTL = 3, 5, 6
HOME = (-30.072, -51.12, 70.0)
POIS = [offset(HOME[0], HOME[1], 200.0, 0.0), offset(HOME[0], HOME[1], 0.0, 200.0)]


class Vehicle(Flight):
    """A vehicle's tlog, as its executive's link writes one: its autopilot's messages and its executive's."""

    def __init__(self, folder, name, sysid):
        super().__init__(folder, name, sysid)
        self.name = name

    def at(self, t, lat, lon, rel_m, battery=80):
        self.put(t, self.autopilot, M.MAVLink_global_position_int_message(
            int(t * 1000), int(lat * 1e7), int(lon * 1e7), int((HOME[2] + rel_m) * 1000), int(rel_m * 1000),
            0, 0, 0, 0))
        self.put(t, self.autopilot, M.MAVLink_sys_status_message(0, 0, 0, 500, 11000, 1500, battery, 0, 0, 0, 0, 0,
                                                                 0))

    def upload(self, t, points):
        self.put(t, self.us, M.MAVLink_mission_count_message(1, 1, len(points) + 1, 0))
        for seq, (lat, lon) in enumerate(points, start=1):
            self.put(t, self.us, M.MAVLink_mission_item_int_message(
                1, 1, seq, 3, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), 40, 0))

    def reached(self, t, seq):
        self.put(t, self.autopilot, M.MAVLink_mission_item_reached_message(seq))

    def fly(self, points, t0=0.0, end=60.0, rel_m=40.0, battery=80, land=True, lateral=(0.0, 0.0), sent=None):
        """Airborne from t0 in AUTO, a fix a second along a line through ``points`` (each reached), then down;
        ``sent``: the waypoints uploaded, if not ``points``."""
        self.upload(t0, points if sent is None else sent)
        path = [HOME[:2], *points, HOME[:2]]
        steps = int(end - t0)
        for k in range(steps + 1):
            t = t0 + k
            s = k / steps * (len(path) - 1)
            i = min(int(s), len(path) - 2)
            f = s - i
            lat = path[i][0] + f * (path[i + 1][0] - path[i][0])
            lon = path[i][1] + f * (path[i + 1][1] - path[i][1])
            lat, lon = offset(lat, lon, *lateral)
            self.heartbeat(t, AUTO)
            charge = battery(t) if callable(battery) else battery
            self.at(t, lat, lon, rel_m if 0 < k < steps or not land else 0.0, charge)
        for seq in range(1, len(points) + 1):
            self.reached(t0 + seq * (end - t0) / (len(points) + 1), seq)
        if land:
            self.put(end + 1, self.autopilot, M.MAVLink_extended_sys_state_message(0, M.MAV_LANDED_STATE_ON_GROUND))
            self.heartbeat(end + 1, RTL, armed=False)

    def close(self):
        self.tlog.close()


def world(names=("alpha", "bravo"), faults=()):
    vehicles = [{"name": n, "home": [HOME[0], HOME[1], HOME[2]], "autopilot": "ardupilot", "sysid": k + 1,
                 "connection": f"udpin:0.0.0.0:{14551 + k}"} for k, n in enumerate(names)]
    return FleetWorld(1, 1, {"vehicles": vehicles, "work": [list(p) for p in POIS],
                             "separation": {"horizontal_m": 15, "layer_m": 5}},
                      dict.fromkeys(names, "ardupilot"), {n: [] for n in names}, list(faults))


def folder_of(tmp_path, events=(), uncovered=None, w=None, alt=None):
    w = w or world()
    (tmp_path / "coordinator.jsonl").write_text("".join(json.dumps({"time": START + e[0], "kind": e[1], **e[2]})
                                                        + "\n" for e in [(0.0, "release", {}), *events]))
    pois = [{"lat": a, "lon": b, "alt": alt} for a, b in POIS]
    (tmp_path / "coordinator.json").write_text(json.dumps({"speedup": 1.0, "uncovered": uncovered or {}, "pois": pois}))
    (tmp_path / "summary.json").write_text(json.dumps({"pois": []}))
    return read_run_folder(tmp_path, w)


def _rules(found):
    return [v.rule for v in found]


def test_every_poi_flown_by_exactly_one(tmp_path):
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.fly([POIS[1]], rel_m=45)
    a.close(), b.close()
    assert every_poi_accounted(folder_of(tmp_path), lambda t: t) == []


def test_a_poi_flown_twice(tmp_path):
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0], POIS[1]])
    b.fly([POIS[1]], rel_m=45)
    a.close(), b.close()
    found = every_poi_accounted(folder_of(tmp_path), lambda t: t)
    assert _rules(found) == ["every_poi_accounted"] and "PoI 2 flown by 2 vehicles: alpha, bravo" in found[0].detail


def test_a_poi_flown_twice_by_a_silent_vehicle_flying_on_is_named_not_a_violation(tmp_path):
    """bravo's API fell silent with PoI 2 left; alpha took it in the re-plan, bravo flew on: named, with why."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0], POIS[1]])
    b.fly([POIS[1]], rel_m=45)
    a.close(), b.close()
    dropout = (5.0, "dropout", {"vehicle": "bravo", "left": [1], "message": "bravo dropped out: its onboard API has "
                                "not answered for 10 s (lost_after_s 10); 1 of its PoIs not reached"})
    twice: list[dict] = []
    assert every_poi_accounted(folder_of(tmp_path, [dropout]), lambda t: t, twice) == []
    assert [(t["poi"], t["vehicles"]) for t in twice] == [(2, ["alpha", "bravo"])]
    assert "has not answered" in twice[0]["reason"] and "flew its uploaded route on" in twice[0]["reason"]
    # Its executive killed (-9), its autopilot flying on (seed 7, mission 14 of a fleet campaign): the same.
    killed = (5.0, "dropout", {"vehicle": "bravo", "left": [1], "message": "bravo dropped out: its executive ended "
                               "without a summary (killed?); 1 of its PoIs not reached"})
    twice = []
    assert every_poi_accounted(folder_of(tmp_path, [killed]), lambda t: t, twice) == []
    assert [(t["poi"], t["vehicles"]) for t in twice] == [(2, ["alpha", "bravo"])]
    battery = (5.0, "dropout", {"vehicle": "bravo", "left": [1], "message": "bravo dropped out: emergency "
                                "battery_low in charge; 1 of its PoIs not reached"})
    found = every_poi_accounted(folder_of(tmp_path, [battery]), lambda t: t, twice)  # heard: a fault
    assert _rules(found) == ["every_poi_accounted"]


def test_a_poi_passed_but_not_its_own_is_not_flown(tmp_path):
    """bravo crosses alpha's PoI on its way: not flown by bravo (never sent it)."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]])
    b.fly([POIS[0], POIS[1]], rel_m=45, sent=[POIS[1]])
    a.close(), b.close()
    assert every_poi_accounted(folder_of(tmp_path), lambda t: t) == []


def test_a_poi_passed_over_on_a_transit_layer_is_not_flown(tmp_path):
    """bravo, sent PoI 1 (at 40 m) as a waypoint, passes over it at 50 m (its layer, on its way down to it, when
    it dropped out): alpha flew it at 40 m, and only alpha flew it."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.fly([POIS[0], POIS[1]], rel_m=50, sent=[POIS[0], POIS[1]])
    a.close(), b.close()
    found = every_poi_accounted(folder_of(tmp_path, alt=40.0), lambda t: t)
    assert len(found) == 1 and found[0].detail.startswith("PoI 2 flown by no vehicle"), found  # bravo only over it
    assert every_poi_accounted(folder_of(tmp_path), lambda t: t)[0].detail.startswith("PoI 1 flown by 2 vehicles")


def test_a_poi_passed_over_on_the_way_home_is_not_flown(tmp_path):
    """Fleet campaign seed 7, mission 102: alpha, sent both PoIs, flew the first, and its battery_low return (RTL,
    its executive's) passed 3 m from the second at its altitude; bravo took that one in the re-plan and flew it."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    b.fly([POIS[1]], rel_m=40, sent=[POIS[1]])
    a.upload(0.0, POIS)
    path = [HOME[:2], POIS[0], POIS[1], HOME[:2]]  # to PoI 1, then home by way of PoI 2
    for k in range(61):
        s = k / 60 * 3
        i = min(int(s), 2)
        lat, lon = (path[i][n] + (s - i) * (path[i + 1][n] - path[i][n]) for n in (0, 1))
        if k == 20:
            a.reached(k, 1)
            a.mode(k, RTL)
        a.heartbeat(k, AUTO if k <= 20 else RTL)
        a.at(k, lat, lon, 40.0 if 0 < k < 60 else 0.0)
    a.close(), b.close()
    run = folder_of(tmp_path, alt=40.0)
    assert every_poi_accounted(run, lambda t: t) == []
    assert run.vehicles["alpha"].homeward and run.vehicles["alpha"].homeward[0][0] == START + 21


def test_a_poi_a_pilot_lands_a_vehicle_through_is_not_flown(tmp_path):
    """Fleet campaign seed 7, mission 93: charlie, coming down over its first PoI, was taken over (LOITER, then
    LAND) and landed through it; alpha flew it after charlie's drop-out, and only alpha flew it."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[1]], rel_m=40)
    b.upload(0.0, [POIS[1]])
    for k in range(30):  # 50 m over PoI 2 from t=0; LOITER nobody asked for at t=5, then down through 40 m
        b.heartbeat(k, AUTO if k < 5 else LOITER)
        b.at(k, *POIS[1], 50.0 - max(0, k - 5) * 2.0)
    a.close(), b.close()
    run = folder_of(tmp_path, alt=40.0)
    assert [f.detail for f in every_poi_accounted(run, lambda t: t)] == [
        "PoI 1 flown by no vehicle, and not reported uncovered"]  # (not this test's), and PoI 2 by alpha alone
    assert passed(run.vehicles["bravo"], *POIS[1], 40.0)  # in the pilot's hands, it did come down through it


def test_a_poi_its_autopilot_said_it_reached_between_two_fixes_is_flown(tmp_path):
    """Fleet campaign seed 7, mission 49: bravo came down to its PoI at 40 m at 1.5 m/s, reached it (its autopilot
    said so) between two fixes and climbed on; the nearest fix was 1.04 m above. Its word counts where the track
    passed over the PoI and before any takeover; without it, 1.04 m above is not flown."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.upload(0.0, [POIS[1]])
    for k, rel in enumerate((45.0, 43.0, 41.04, 41.5, 43.0)):
        b.heartbeat(k, AUTO)
        b.at(k, *POIS[1], rel)
    b.reached(2.3, 1)
    a.close(), b.close()
    assert every_poi_accounted(folder_of(tmp_path, alt=40.0), lambda t: t) == []
    (tmp_path / "bravo.tlog").unlink()
    b = Vehicle(tmp_path, "bravo", 2)
    b.upload(0.0, [POIS[1]])
    for k, rel in enumerate((45.0, 43.0, 41.04, 41.5, 43.0)):  # the same, unsaid
        b.heartbeat(k, AUTO)
        b.at(k, *POIS[1], rel)
    b.close()
    found = every_poi_accounted(folder_of(tmp_path, alt=40.0), lambda t: t)
    assert [f.detail for f in found] == ["PoI 2 flown by no vehicle, and not reported uncovered"], found


def test_a_poi_a_vehicle_was_thrown_across_is_not_flown(tmp_path):
    """Fleet campaign seed 7, mission 24: charlie, sent PoIs 33 and 34, was pushed 540 m (push:540@104.1) and
    never came within 52 m of either; the straight line from its last fix before the push to its first after ran
    over both, and they counted as flown by charlie and by alpha, who flew them after charlie's drop-out."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.upload(0.0, [POIS[0], POIS[1]])
    south, north = offset(*POIS[0], -100.0, 0.0), offset(*POIS[0], 100.0, 0.0)
    for k in range(20):  # a fix a second, flying towards POIS[0] from 100 m south; at 10 s thrown 200 m north
        b.heartbeat(k, AUTO)
        b.at(k, *offset(*(south if k < 10 else north), k % 10 * 2.0, 0.0), 45.0)
    b.fly([POIS[1]], t0=20, rel_m=45)
    a.close(), b.close()
    assert every_poi_accounted(folder_of(tmp_path), lambda t: t) == []


def test_a_poi_nobody_flew_nor_reported(tmp_path):
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]])
    b.fly([], rel_m=45)
    a.close(), b.close()
    found = every_poi_accounted(folder_of(tmp_path), lambda t: t)
    assert _rules(found) == ["every_poi_accounted"] and "PoI 2 flown by no vehicle, and not reported" in found[0].detail
    # Reported uncovered, nobody flying its mission then (t=70: both down): the reason holds.
    why = "alpha dropped out (battery) and no vehicle is still flying its mission"
    kept = folder_of(tmp_path, [(70.0, "dropout", {"vehicle": "alpha", "left": [1]}),
                                (70.0, "uncovered", {"poi": 2, "message": why})], {"1": why})
    assert every_poi_accounted(kept, lambda t: t) == []


def test_no_vehicle_flying_its_mission_that_was(tmp_path):
    """bravo still had its own PoI ahead at t=10: "no vehicle is still flying its mission" does not hold."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([], end=20)
    b.fly([POIS[0]], rel_m=45)
    a.close(), b.close()
    why = "alpha dropped out (battery) and no vehicle is still flying its mission"
    run = folder_of(tmp_path, [(10.0, "dropout", {"vehicle": "alpha", "left": [1]}),
                               (10.0, "uncovered", {"poi": 2, "message": why})], {"1": why})
    found = every_poi_accounted(run, lambda t: t)
    assert _rules(found) == ["every_poi_accounted"] and "bravo still flew its mission then" in found[0].detail


def test_no_vehicle_had_the_charge_checked_against_the_estimate(tmp_path):
    why = "PoI 2: no vehicle has the charge for it with the rest of its route"
    for battery, broken in ((95, True), (21, False)):
        here = tmp_path / str(battery)
        here.mkdir()
        a, b = Vehicle(here, "alpha", 1), Vehicle(here, "bravo", 2)
        a.fly([], end=20)
        b.fly([POIS[0]], rel_m=45, battery=battery)
        a.close(), b.close()
        (here / "fleet.yaml").write_text(fleet_yaml())
        run = folder_of(here, [(10.0, "dropout", {"vehicle": "alpha", "left": [1]}),
                               (10.0, "uncovered", {"poi": 2, "message": why})], {"1": why})
        found = every_poi_accounted(run, lambda t: t)
        assert bool(found) is broken, found
        if broken:
            assert "bravo had the charge for it" in found[0].detail


def test_no_vehicle_had_the_charge_checked_with_the_pack_its_flight_has_shown(tmp_path):
    """bravo at 40 % at t=40, but its pack drained 1.5 % a second since it took off: the coordinator plans a
    survivor with the endurance its flight has shown (as its own check of the change does), so it had not."""
    why = "PoI 2: no vehicle has the charge for it with the rest of its route"
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([], end=20)
    b.fly([POIS[0]], end=100, rel_m=45, battery=lambda t: round(100 - 1.5 * t))
    a.close(), b.close()
    (tmp_path / "fleet.yaml").write_text(fleet_yaml())
    run = folder_of(tmp_path, [(40.0, "dropout", {"vehicle": "alpha", "left": [1]}),
                               (40.0, "uncovered", {"poi": 2, "message": why})], {"1": why})
    assert every_poi_accounted(run, lambda t: t) == []


def test_separation(tmp_path):
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.fly([POIS[0]], rel_m=42, lateral=(5.0, 0.0))  # 5 m to the north, 2 m above: too close
    a.close(), b.close()
    found, closest = separation(folder_of(tmp_path), lambda t: t)
    assert _rules(found) == ["separation"] and "alpha and bravo 5.0 m apart" in found[0].detail
    assert closest is not None and 4.5 < closest < 5.5


def test_a_loss_of_separation_says_how_close_at_the_closest_from_when_it_was_first_lost(tmp_path):
    # Fleet campaign seed 7, mission 36: first lost at 14.9 m, reported so; alpha flew on to 10.6 m.
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    for t in range(0, 30):
        a.heartbeat(t, AUTO), b.heartbeat(t, AUTO)
        a.at(t, *offset(*POIS[0], 0.0, 30.0 - 2.0 * t if t < 15 else 2.0 * t - 30.0), 40.0)  # to 0 m and back
        b.at(t + 0.1, *offset(*POIS[0], 10.0, 0.0), 40.0)
    a.close(), b.close()
    (found,), _ = separation(folder_of(tmp_path), lambda t: t - START)
    assert found.detail.startswith("alpha and bravo 10.0 m apart horizontally") and "at t=15.0 s" in found.detail
    assert found.t == pytest.approx(10.0, abs=0.2)  # first under 15 m: 10 m east and 10 m north, at 10 s


def test_separation_kept_by_the_layers_or_the_ground(tmp_path):
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.fly([POIS[0]], rel_m=46, lateral=(5.0, 0.0))  # a layer apart
    a.close(), b.close()
    assert separation(folder_of(tmp_path), lambda t: t)[0] == []


@pytest.mark.parametrize(("above_m", "broken"), [(4.9, False), (4.1, False), (3.9, True)])
def test_adjacent_layers_held_to_within_a_metre_are_apart(tmp_path, above_m, broken):
    """Layers 5 m apart flown 4.9-5.0 m apart (ArduCopter SITL) keep separation; 3.9 m is one level."""
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.fly([POIS[0]], rel_m=40 + above_m, lateral=(5.0, 0.0))
    a.close(), b.close()
    assert _rules(separation(folder_of(tmp_path), lambda t: t)[0]) == (["separation"] if broken else [])


def test_separation_not_held_to_a_vehicle_under_its_pilot(tmp_path):
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    a.fly([POIS[0]], rel_m=40)
    b.heartbeat(0.5, AUTO)
    b.heartbeat(0.6, LOITER)  # nobody asked: the pilot has it from here
    b.fly([POIS[0]], t0=1.0, rel_m=42, lateral=(5.0, 0.0))
    a.close(), b.close()
    assert separation(folder_of(tmp_path), lambda t: t)[0] == []


@pytest.mark.parametrize(("stays_s", "broken"), [(3, False), (20, True)])
def test_separation_lost_to_a_push_is_held_to_the_rule_once_the_vehicle_can_have_flown_back(tmp_path, stays_s,
                                                                                               broken):
    # Fleet campaign seed 1, mission 14: charlie thrown 27 m west (push:27/270) to 1.1 m from bravo. Nobody's doing
    # while it flies back; the pair still together long after is a loss of separation.
    a, b = Vehicle(tmp_path, "alpha", 1), Vehicle(tmp_path, "bravo", 2)
    for t in range(0, 60):
        a.heartbeat(t, AUTO), b.heartbeat(t, AUTO)
        a.at(t, *POIS[0], 40.0)
        north = 5.0 if 20 <= t < 20 + stays_s else 40.0  # thrown 35 m south at 20 s
        b.at(t + 0.5, *offset(*POIS[0], north, 0.0), 41.0)
    a.close(), b.close()
    found, _ = separation(folder_of(tmp_path), lambda t: t)
    assert _rules(found) == (["separation"] if broken else []), found


def test_reallocation_in_time(tmp_path):
    a = Vehicle(tmp_path, "alpha", 1)
    a.fly([POIS[0]])
    a.close()
    dropout = (10.0, "dropout", {"vehicle": "alpha", "left": [0, 1]})
    never = folder_of(tmp_path, [dropout])
    assert "never re-planned" in reallocation_in_time(never)[0].detail
    slow = folder_of(tmp_path, [dropout, (19.0, "reallocation", {
        "dropped": "alpha", "left": [0, 1], "accepted_s": 9.0,
        "sent": [{"vehicle": "bravo", "pois": [0, 1], "accepted": True}], "uncovered": []})])
    assert "re-planned in 9.00 s (at most 5)" in reallocation_in_time(slow)[0].detail
    lost = folder_of(tmp_path, [dropout, (11.0, "reallocation", {
        "dropped": "alpha", "left": [0, 1], "accepted_s": 1.0,
        "sent": [{"vehicle": "bravo", "pois": [0], "accepted": True}], "uncovered": []})])
    assert "PoIs 2 neither taken" in reallocation_in_time(lost)[0].detail
    kept = folder_of(tmp_path, [dropout, (11.0, "reallocation", {
        "dropped": "alpha", "left": [0, 1], "accepted_s": 1.0,
        "sent": [{"vehicle": "bravo", "pois": [0], "accepted": True}], "uncovered": [[1, "no vehicle ..."]]})])
    assert reallocation_in_time(kept) == []
    # The waits to ask again a survivor that refused for the moment (on the ground, no position yet) are its own.
    waited = folder_of(tmp_path, [dropout, (23.0, "reallocation", {
        "dropped": "alpha", "left": [0, 1], "accepted_s": 13.0, "waited_s": 12.0,
        "sent": [{"vehicle": "bravo", "pois": [0, 1], "accepted": True}], "uncovered": []})])
    assert reallocation_in_time(waited) == []
    slow_too = folder_of(tmp_path, [dropout, (29.0, "reallocation", {
        "dropped": "alpha", "left": [0, 1], "accepted_s": 19.0, "waited_s": 12.0,
        "sent": [{"vehicle": "bravo", "pois": [0, 1], "accepted": True}], "uncovered": []})])
    assert "re-planned in 7.00 s (at most 5), besides 12 s waiting" in reallocation_in_time(slow_too)[0].detail
    # PoIs a survivor holds already (a silent one heard again flies its own on) are accounted, not lost.
    held = folder_of(tmp_path, [dropout, (10.0, "reallocation", {
        "dropped": "alpha", "left": [0, 1], "accepted_s": 0.0, "sent": [], "uncovered": [],
        "kept": {"bravo": [0, 1]}})])
    assert reallocation_in_time(held) == []


def test_hands_off_after_a_takeover(tmp_path):
    a = Vehicle(tmp_path, "alpha", 1)
    a.fly([POIS[0]], end=30, land=False)
    a.heartbeat(31, LOITER)
    a.heartbeat(32, LOITER)
    a.put(33, a.us, M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 17, 0, 0, 0, 0, 0))  # BRAKE
    a.close()
    killed = world(("alpha",), [FleetFault("executive_killed", 40.0, "alpha")])
    found = check_fleet(folder_of(tmp_path, w=killed)).violations
    assert "hands_off" in _rules(found), found
    b = Vehicle(tmp_path / "kept", "alpha", 1) if (tmp_path / "kept").mkdir() is None else None
    b.fly([POIS[0]], end=30, land=False)
    b.heartbeat(31, LOITER)
    b.close()
    assert "hands_off" not in _rules(check_fleet(folder_of(tmp_path / "kept", w=killed)).violations)


def test_every_vehicle_ends_on_the_ground(tmp_path):
    a = Vehicle(tmp_path, "alpha", 1)
    a.fly([POIS[0]], land=False)
    a.close()
    run = folder_of(tmp_path, w=world(("alpha",)))
    found = ends_on_ground(run.vehicles["alpha"], killed=False)
    assert _rules(found) == ["ends_on_ground"] and "alpha ends armed at 40 m" in found[0].detail
    assert ends_on_ground(run.vehicles["alpha"], killed=True) == []  # its tlog stops at the kill
    b = Vehicle(tmp_path / "kept", "alpha", 1) if (tmp_path / "kept").mkdir() is None else None
    b.fly([POIS[0]])
    b.close()
    assert ends_on_ground(folder_of(tmp_path / "kept", w=world(("alpha",))).vehicles["alpha"], killed=False) == []


def fleet_yaml():
    """The world's fleet file (its vehicles' packs: the charge's estimate), over the flagship survey."""
    import yaml
    root = Path(__file__).resolve().parents[3]
    return yaml.safe_dump({"name": "two", **world().fleet_document, "mission": str(root / "missions" / "survey.yaml")})
