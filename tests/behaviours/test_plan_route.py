import pytest

from behaviours import PlanRoute
from executive.mission_files import MissionDocument
from executive.pois import Poi
from tests.fakes import Status

# Three PoIs east of home, given far-near-middle: the shortest round trip visits them near to far and back.
FAR, NEAR, MID = Poi(-30.0720, -51.1100, name="far"), Poi(-30.0720, -51.1180), Poi(-30.0720, -51.1140)


def test_orders_the_pois_and_estimates_the_flight(board):
    board.put("pois", [FAR, NEAR, MID])
    b = PlanRoute(altitude_m=40, end="land")
    assert board.tick(b) == Status.SUCCESS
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
    assert board.tick(PlanRoute(altitude_m=40, method="as-given")) == Status.SUCCESS
    assert board.get("pois") == [FAR, NEAR, MID] and board.get("route").closed


def test_a_file_flown_as_it_is_keeps_its_order(board):
    board.put("pois", [FAR, NEAR, MID])
    board.put("file_mission", MissionDocument(None, "wpl", (FAR, NEAR, MID), ()))
    assert board.tick(PlanRoute(altitude_m=40)) == Status.SUCCESS
    assert board.get("route").method == "as-given" and board.get("pois")[0] is FAR


def test_not_enough_battery_fails_before_anything_is_sent(board):
    board.put("pois", [FAR, NEAR, MID])
    board.update(battery_remaining_pct=30.0)
    b = PlanRoute(altitude_m=40, endurance_min=1.0, battery_reserve_pct=20)
    assert board.tick(b) == Status.FAILURE
    assert "not enough battery" in b.feedback_message and "30 % left less the 20 % reserve is 10 %" in \
        b.feedback_message
    assert board.vehicle.sent == []


def test_unknown_charge_warns_and_goes_on(board, caplog):
    board.put("pois", [NEAR])
    board.update(battery_remaining_pct=None)
    b = PlanRoute(altitude_m=40)
    assert board.tick(b) == Status.SUCCESS and "battery charge unknown" in b.feedback_message
    assert "could not be checked" in caplog.text


def test_a_poi_beyond_the_fence_from_the_real_home_fails(board):
    board.put("pois", [NEAR, Poi(-30.0720, -51.1000, where="p.csv:3")])
    b = PlanRoute(altitude_m=40, max_distance_m=800)
    assert board.tick(b) == Status.FAILURE
    assert "PoI 2 (p.csv:3) is 1925 m from home, beyond max_distance_m 800 m" in b.feedback_message


def test_no_take_off_point_yet(board):
    board.put("pois", [NEAR])
    board.update(home_lat_deg=None, home_lon_deg=None, lat_deg=None, lon_deg=None)
    b = PlanRoute(altitude_m=40)
    assert board.tick(b) == Status.FAILURE and "no home or position" in b.feedback_message
