from behaviours import BatteryCritical, BatteryLow
from tests.fakes import Status, flying, snapshot


def test_remaining_pct_fires_on_first_reading_and_latches(board):
    board.set(flying(battery_remaining_pct=30))
    b = BatteryLow(remaining_pct=25)
    assert board.tick(b) == Status.FAILURE
    board.set(flying(battery_remaining_pct=24))
    assert board.tick(b) == Status.SUCCESS
    assert board.get("emergency") == ("battery_low",)
    assert "24%" in board.get("emergency_detail")["battery_low"]
    board.set(flying(battery_remaining_pct=60))  # a reading that recovers changes nothing
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_voltage_needs_the_debounce(board):
    b = BatteryLow(remaining_pct=0, voltage_v=10.8, debounce_s=2)
    board.set(flying(battery_voltage_v=10.5, time=0))
    assert board.tick(b) == Status.FAILURE  # a sag in a climb
    board.set(flying(battery_voltage_v=11.2, time=1))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(battery_voltage_v=10.6, time=2))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(battery_voltage_v=10.6, time=3.9))
    assert board.tick(b) == Status.FAILURE
    board.set(flying(battery_voltage_v=10.6, time=4.0))
    assert board.tick(b) == Status.SUCCESS


def test_critical_and_low_are_separate_branches(board):
    low, critical = BatteryLow(), BatteryCritical()
    board.set(flying(battery_remaining_pct=20))
    assert board.tick(low) == Status.SUCCESS
    assert board.tick(critical) == Status.FAILURE
    board.set(flying(battery_remaining_pct=9))
    assert board.tick(critical) == Status.SUCCESS
    assert board.get("emergency") == ("battery_low", "battery_critical")


def test_fires_before_take_off(board):
    board.set(snapshot(battery_remaining_pct=15))
    assert board.tick(BatteryLow()) == Status.SUCCESS


def test_post_flight_never_fires(board):
    b = BatteryLow()
    board.set(flying(battery_remaining_pct=40))
    board.tick(b)
    board.set(snapshot(armed=False, battery_remaining_pct=10))  # landed and disarmed
    assert board.tick(b) == Status.FAILURE
    assert board.get("emergency") == ()


def test_unknown_reading_does_not_fire(board):
    board.set(flying(battery_remaining_pct=None, battery_voltage_v=None))
    assert board.tick(BatteryCritical(voltage_v=10.5)) == Status.FAILURE
