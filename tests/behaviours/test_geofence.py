from behaviours import GeofenceBreach
from tests.fakes import HOME, Status, flying, snapshot


def test_distance_breach(board):
    b = GeofenceBreach(max_distance_m=500)
    board.set(flying(lat_deg=HOME[0] - 0.004))  # ~445 m south
    assert board.tick(b) == Status.FAILURE
    board.set(flying(lat_deg=HOME[0] - 0.005))  # ~556 m
    assert board.tick(b) == Status.SUCCESS
    assert board.get("emergency") == ("geofence",)
    board.set(flying())
    assert board.tick(b) == Status.SUCCESS  # latched


def test_altitude_breach(board):
    b = GeofenceBreach(max_altitude_m=100)
    board.set(flying(alt_rel_m=99))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(alt_rel_m=101))
    assert board.tick(b) == Status.SUCCESS


def test_home_falls_back_to_where_it_armed(board):
    b = GeofenceBreach(max_distance_m=100)
    board.set(flying(home_lat_deg=None, home_lon_deg=None, lat_deg=10.0, lon_deg=10.0))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(home_lat_deg=None, home_lon_deg=None, lat_deg=10.002, lon_deg=10.0))
    assert board.tick(b) == Status.SUCCESS


def test_off_and_on_the_ground(board):
    board.set(snapshot(lat_deg=0.0, lon_deg=0.0))
    assert board.tick(GeofenceBreach(max_distance_m=10)) == Status.FAILURE  # not armed
    board.set(flying(lat_deg=0.0))
    assert board.tick(GeofenceBreach()) == Status.FAILURE  # both limits off
