import os
import signal
import time

import pytest

from behaviours import PlanRoute
from executive.mission.files import MissionDocument
from executive.mission.types import Poi
from tests.fakes import Status


def plan(board, b, timeout_s=30.0):
    """Tick until the planning (in its worker process) is over."""
    end = time.monotonic() + timeout_s
    while (status := board.tick(b)) == Status.RUNNING:
        assert time.monotonic() < end, "still planning"
        assert "planning a route over" in b.feedback_message
        time.sleep(0.01)
    return status


# Three PoIs east of home, given far-near-middle: the shortest round trip visits them near to far and back.
FAR, NEAR, MID = Poi(-30.0720, -51.1100, name="far"), Poi(-30.0720, -51.1180), Poi(-30.0720, -51.1140)


def test_orders_the_pois_and_estimates_the_flight(board):
    board.put("pois", [FAR, NEAR, MID])
    b = PlanRoute(altitude_m=40, end="land")
    assert plan(board, b) == Status.SUCCESS
    assert [p.lon for p in board.get("pois")] == [NEAR.lon, MID.lon, FAR.lon]
    route = board.get("route")
    assert route.order == (1, 2, 0) and not route.closed and route.method == "best"
    assert route.length_m == pytest.approx(963.7, abs=1.0)  # 0.01 deg of longitude at 30 S, geodesic
    # climb 40 m at 2.5 m/s, 963.7 m at 5 m/s, descent 40 m at 1.5 m/s
    assert route.flight_time_s == pytest.approx(16 + 963.7 / 5 + 40 / 1.5, abs=0.5)
    assert route.battery_needed_pct == pytest.approx(100 * route.flight_time_s / 900)
    assert "3 PoIs" in b.feedback_message and "battery 100 %" in b.feedback_message
    assert board.vehicle.sent == []


def test_as_given_keeps_the_order(board):
    board.put("pois", [FAR, NEAR, MID])
    assert plan(board, PlanRoute(altitude_m=40, method="as-given")) == Status.SUCCESS
    assert board.get("pois") == [FAR, NEAR, MID] and board.get("route").closed


def test_a_file_flown_as_it_is_keeps_its_order(board):
    board.put("pois", [FAR, NEAR, MID])
    board.put("file_mission", MissionDocument(None, "wpl", (FAR, NEAR, MID), ()))
    assert plan(board, PlanRoute(altitude_m=40)) == Status.SUCCESS
    assert board.get("route").method == "as-given" and board.get("pois")[0] is FAR


def test_not_enough_battery_fails_before_anything_is_sent(board):
    board.put("pois", [FAR, NEAR, MID])
    board.update(battery_remaining_pct=30.0)
    b = PlanRoute(altitude_m=40, endurance_min=1.0, battery_reserve_pct=20)
    assert plan(board, b) == Status.FAILURE
    assert "not enough battery" in b.feedback_message and "30 % left less the 20 % reserve is 10 %" in \
        b.feedback_message
    assert board.vehicle.sent == []


def test_unknown_charge_warns_and_goes_on(board, caplog):
    board.put("pois", [NEAR])
    board.update(battery_remaining_pct=None)
    b = PlanRoute(altitude_m=40)
    assert plan(board, b) == Status.SUCCESS and "battery charge unknown" in b.feedback_message
    assert "could not be checked" in caplog.text


def test_a_poi_beyond_the_fence_from_the_real_home_fails(board):
    board.put("pois", [NEAR, Poi(-30.0720, -51.1000, where="p.csv:3")])
    b = PlanRoute(altitude_m=40, max_distance_m=800)
    assert plan(board, b) == Status.FAILURE
    assert b.feedback_message == ("p.csv:3: PoI 2 at -30.0720000, -51.1000000 is 1925 m from home, beyond "
                                  "max_distance_m 800 m")


def _fenced(board, *shapes, **limits):
    from executive.mission.fence import Geofence
    from executive.mission.pois import PoiSource
    from executive.tree.blackboard import MissionContext
    board.put("mission", MissionContext("m", PoiSource(inline=()), geofence=Geofence(tuple(shapes), **limits)))


def test_a_poi_above_the_fences_ceiling_fails_with_checks_reason(board):
    _fenced(board, max_altitude_m=120.0)
    board.put("pois", [NEAR, Poi(-30.0720, -51.1140, alt=150, where="p.csv:3")])
    b = PlanRoute(altitude_m=40)
    assert plan(board, b) == Status.FAILURE
    assert b.feedback_message == "p.csv:3: PoI 2: altitude 150 m is above the geofence ceiling max_altitude_m 120 m"


def test_a_take_off_point_inside_an_exclusion_zone_fails_by_its_name_without_a_traceback(board, caplog):
    from executive.mission.fence import FenceShape
    _fenced(board, FenceShape(False, center=(-30.0720, -51.1200), radius_m=50, where="m.yaml:8:18"))
    board.put("pois", [NEAR])
    b = PlanRoute(altitude_m=40)
    assert plan(board, b) == Status.FAILURE
    assert b.feedback_message == ("the take-off point is inside the exclusion circle of 50 m at m.yaml:8:18 "
                                  "(-30.0720000, -51.1200000)")
    assert "Traceback" not in caplog.text


def test_a_point_only_within_a_zones_margin_fails_without_a_traceback(board, caplog):
    from executive.mission.fence import FenceShape
    _fenced(board, FenceShape(False, center=(-30.0720, -51.1180 + 0.00055), radius_m=50, where="m.yaml:8:18"))
    board.put("pois", [NEAR])  # 52.9 m from the circle's centre: outside it, inside its 5 m margin
    b = PlanRoute(altitude_m=40)
    assert plan(board, b) == Status.FAILURE
    assert "is within fence_margin_m 5 m of a fence zone's edge" in b.feedback_message, b.feedback_message
    assert "Traceback" not in caplog.text and "ValueError" not in b.feedback_message


def test_no_take_off_point_yet(board):
    board.put("pois", [NEAR])
    board.update(home_lat_deg=None, home_lon_deg=None, lat_deg=None, lon_deg=None)
    b = PlanRoute(altitude_m=40)
    assert plan(board, b) == Status.FAILURE and "no home or position" in b.feedback_message


def _alive(pid):
    """The process runs (not ended, nor ended and not yet reaped: a zombie counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_the_tick_never_waits_for_the_planner_and_a_halt_stops_it(board):
    board.put("pois", [FAR, NEAR, MID])
    b = PlanRoute(altitude_m=40)
    assert board.tick(b) == Status.RUNNING  # the first tick only starts the worker
    pid = b.planning.pid
    b.stop(Status.INVALID)  # an emergency branch took over
    assert not _alive(pid) and b.planning is None
    assert board.get("route") is None


def test_a_planner_error_reaches_the_leaf(tmp_path):
    import pickle

    from executive.mission.route.worker import plan_to_file
    source, target = tmp_path / "in.pickle", tmp_path / "out.pickle"
    source.write_bytes(pickle.dumps(([NEAR], (-30.072, -51.12), None, False, (), None, ())))  # no parameters: it raises
    plan_to_file(str(source), str(target))
    kind, text = pickle.loads(target.read_bytes())
    assert kind == "error" and text.startswith("AttributeError")


def test_a_worker_that_dies_is_a_failure_not_a_hang(board):
    board.put("pois", [FAR, NEAR, MID])
    b = PlanRoute(altitude_m=40)
    assert board.tick(b) == Status.RUNNING
    os.kill(b.planning.pid, signal.SIGKILL)
    assert plan(board, b) == Status.FAILURE
    assert "route planning failed: the planning process ended" in b.feedback_message


def test_legs_go_round_the_missions_exclusion_zone_and_the_mission_flies_the_detour(board):
    import math

    from behaviours import BuildMission
    from executive.mission.fence import FenceShape, Geofence
    from executive.mission.pois import PoiSource
    from executive.tree.blackboard import MissionContext
    pytest.importorskip("shapely")
    east = 250 / (111_195.0 * math.cos(math.radians(-30.072)))
    zone = FenceShape(False, center=(-30.072, -51.12 + east), radius_m=60)
    board.put("mission", MissionContext("m", PoiSource(inline=()), geofence=Geofence((zone,))))
    board.update(home_lat_deg=-30.072, home_lon_deg=-51.12, lat_deg=-30.072, lon_deg=-51.12)
    board.put("pois", [Poi(-30.072, -51.12 + 2 * east)])
    b = PlanRoute(altitude_m=40)
    assert plan(board, b) == Status.SUCCESS, b.feedback_message
    route = board.get("route")
    assert len(route.detours) == 2 and all(route.detours)
    built = BuildMission(altitude_m=40)
    assert board.tick(built) == Status.SUCCESS
    mission = board.get("mission_plan")
    assert len(mission.detour_seqs) == sum(len(leg) for leg in route.detours)
