from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.wait_landed import WaitLanded, status_line
from tests.fakes import Status, flying, snapshot


def test_waits_for_landed_state(board):
    board.set(flying())
    b = WaitLanded()
    assert board.tick(b) == Status.RUNNING
    board.set(flying(landed_state=mavlink.MAV_LANDED_STATE_LANDING, alt_rel_m=0.3))
    assert board.tick(b) == Status.RUNNING  # EXTENDED_SYS_STATE outranks altitude
    board.set(flying(landed_state=mavlink.MAV_LANDED_STATE_ON_GROUND, alt_rel_m=0.0))
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []


def test_fallback_without_extended_sys_state(board):
    board.set(flying(landed_state=None, alt_rel_m=10))
    b = WaitLanded()
    assert board.tick(b) == Status.RUNNING
    board.set(flying(landed_state=None, alt_rel_m=0.2))
    assert board.tick(b) == Status.SUCCESS


def test_timeout_and_terminate(board):
    board.set(flying())
    b = WaitLanded(timeout_s=5)
    board.tick(b)
    b.stop(Status.INVALID)
    board.tick(b)
    board.set(flying(time=6))
    assert board.tick(b) == Status.FAILURE

def test_status_lines_while_watching_and_battery_warnings_once(board, caplog):
    b = WaitLanded(report=True, timeout_s=0, until_disarmed=True, status_interval_s=5, battery_low_pct=25,
                   battery_critical_pct=10)
    with caplog.at_level("INFO", logger="bt_exec.watch"):
        for t, pct in ((0, 60), (1, 40), (2, 24), (3, 23), (6, 9), (7, 8), (11, 7)):
            board.set(flying(time=t, battery_remaining_pct=pct, mode="LOITER"))
            assert board.tick(b) == Status.RUNNING
    lines = [r.getMessage() for r in caplog.records]
    status = [x for x in lines if x.startswith("status:")]
    assert len(status) == 3  # t = 0, 6, 11
    assert status[0] == "status: mode LOITER, armed, battery 60 %, alt 40.0 m, 0 m from home"
    assert [x for x in lines if x.startswith("battery low")] == [
        "battery low: 24 % (below 25 %); the executive is not in control"]
    assert len([x for x in lines if x.startswith("battery critical")]) == 1
    assert board.vehicle.sent == []


def test_status_line_on_the_ground_and_without_a_home():
    assert status_line(snapshot(mode="LAND")) == "mode LAND, disarmed, battery 100 %, alt 0.0 m, 0 m from home"
    assert status_line(snapshot(home_lat_deg=None, battery_remaining_pct=None, alt_rel_m=None)) == \
        "mode STABILIZE, disarmed, battery ?, alt ?"


def test_succeeds_only_landed_and_disarmed(board):
    b = WaitLanded(until_disarmed=True)
    board.set(flying(alt_rel_m=0.0, landed_state=1))  # on the ground, still armed
    assert board.tick(b) == Status.RUNNING
    board.set(snapshot(mode="LAND"))
    assert board.tick(b) == Status.SUCCESS
    assert board.vehicle.sent == []
