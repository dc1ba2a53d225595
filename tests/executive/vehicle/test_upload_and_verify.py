"""The upload-and-verify policy that UploadMission and `bt-exec upload` share, against the fake vehicle."""

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import TransferResult
from executive.vehicle.upload_and_verify import UploadAndVerify
from tests.fakes import FakeVehicle

ITEMS = [MissionItem.at(mavlink.MAV_CMD_NAV_WAYPOINT, -30.07 - i * 1e-4, -51.12, 40, frame=3) for i in range(3)]


def _policy(verify=True):
    vehicle = FakeVehicle(autopilot=None)  # no storage table: the read-back is compared strictly
    return vehicle, UploadAndVerify(vehicle, ITEMS, verify=verify)


def test_a_lost_final_ack_with_an_identical_read_back_is_accepted():
    vehicle, policy = _policy()
    up = vehicle.transfers[0]
    up.last_item_requested = True
    up.finish("timeout", seconds=1.6)
    assert policy.poll() is None and policy.transfer is vehicle.transfers[1]  # reading back
    vehicle.transfers[1].finish("accepted", items=ITEMS, seconds=0.1)
    outcome = policy.poll()
    assert outcome.ok and outcome.report.result is TransferResult.ACCEPTED and outcome.report.verified
    assert "final MISSION_ACK never arrived" in outcome.report.detail and outcome.verify_error is None
    assert policy.poll() is outcome  # the same answer on every later call


def test_a_read_back_that_differs_is_a_failure_naming_the_item():
    vehicle, policy = _policy()
    vehicle.transfers[0].finish("accepted")
    policy.poll()
    vehicle.transfers[1].finish("accepted", items=ITEMS[:2] + [MissionItem.at(16, -30.0, -51.12, 40, frame=3)])
    outcome = policy.poll()
    assert not outcome.ok and outcome.report.result is TransferResult.ACCEPTED and not outcome.report.verified
    assert outcome.verify_error.startswith("item 2 (NAV_WAYPOINT): latitude")


def test_a_read_back_that_times_out_is_read_again_once_and_a_second_timeout_fails_the_upload():
    vehicle, policy = _policy()
    vehicle.transfers[0].finish("accepted")
    policy.poll()
    vehicle.transfers[1].finish("timeout", items=ITEMS[:2])
    assert policy.poll() is None and policy.transfer is vehicle.transfers[2]  # read again, at once
    assert policy.note == "read-back timeout: reading the mission back again"
    vehicle.transfers[2].finish("timeout", items=ITEMS[:1])
    outcome = policy.poll()
    assert not outcome.ok and not outcome.report.verified and len(vehicle.transfers) == 3
    assert outcome.message == "read-back failed: timeout (read 2 times)" and outcome.verify_error == "read-back timeout"


def test_a_read_back_timed_out_then_identical_is_accepted_and_says_it_was_read_twice():
    vehicle, policy = _policy()
    up = vehicle.transfers[0]
    up.last_item_requested = True
    up.finish("timeout")  # the final ack lost too: only a read-back can tell
    policy.poll()
    vehicle.transfers[1].finish("timeout")
    policy.poll()
    vehicle.transfers[2].finish("accepted", items=ITEMS)
    outcome = policy.poll()
    assert outcome.ok and outcome.report.verified and "final MISSION_ACK never arrived" in outcome.report.detail
    assert outcome.message == "uploaded and verified 3 items (final ack lost) (read back 2 times: timeout first)"


def test_a_read_back_that_differs_is_never_read_again():
    vehicle, policy = _policy()
    vehicle.transfers[0].finish("accepted")
    policy.poll()
    vehicle.transfers[1].finish("accepted", items=ITEMS[:2])
    assert not policy.poll().ok and len(vehicle.transfers) == 2


def test_without_verify_a_lost_final_ack_is_a_timeout_and_nothing_is_read_back():
    vehicle, policy = _policy(verify=False)
    up = vehicle.transfers[0]
    up.last_item_requested = True
    up.finish("timeout")
    outcome = policy.poll()
    assert not outcome.ok and outcome.report.result is TransferResult.TIMEOUT
    assert [s[0] for s in vehicle.sent] == ["upload"]


def test_not_in_control_sends_nothing_and_reports_nothing():
    vehicle = FakeVehicle()
    vehicle.relinquish("a pilot took over")
    outcome = UploadAndVerify(vehicle, ITEMS).poll()
    assert not outcome.ok and outcome.report is None and "not in control" in outcome.message


class Clock:
    """The flight's clock, moved by the test."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _retrying_policy(verify=False):
    vehicle, clock = FakeVehicle(autopilot=None), Clock()
    return vehicle, clock, UploadAndVerify(vehicle, ITEMS, verify=verify, clock=clock)


def test_a_transient_refusal_is_answered_with_a_fresh_upload_a_second_later_on_the_flights_clock():
    vehicle, clock, policy = _retrying_policy()
    vehicle.transfers[0].finish("denied")
    assert policy.poll() is None and policy.note == "upload refused (denied): sending it again in 1 s (1 of 2)"
    clock.now = 0.5
    assert policy.poll() is None and len(vehicle.transfers) == 1  # not yet: the wait is the flight's second
    clock.now = 1.0
    assert policy.poll() is None and len(vehicle.transfers) == 2 and policy.transfer is vehicle.transfers[1]
    vehicle.transfers[1].finish("accepted")
    outcome = policy.poll()
    assert outcome.ok and outcome.report.refusals == (TransferResult.DENIED,)
    assert outcome.message.endswith("(after 1 refusal: denied; sent again 1 s later)")
    assert [s[0] for s in vehicle.sent] == ["upload", "upload"]


def test_transient_refusals_are_asked_again_twice_then_it_fails_saying_so():
    vehicle, clock, policy = _retrying_policy()
    for n, refusal in enumerate(("error", "operation_cancelled", "error")):
        vehicle.transfers[n].finish(refusal)
        policy.poll()
        clock.now += 1.0
        outcome = policy.poll()
    assert len(vehicle.transfers) == 3
    assert not outcome.ok and outcome.report.result is TransferResult.ERROR
    assert "refused 3 times (error, operation_cancelled, error), not sent again" in outcome.message


def test_what_cannot_change_is_never_sent_again_and_named():
    for refusal, said in (("no_space", "no room for 3 items: not sent again"),
                          ("unsupported_frame", "refuses the items as they are"),
                          ("invalid_param5_x", "refuses the items as they are")):
        vehicle, clock, policy = _retrying_policy()
        vehicle.transfers[0].finish(refusal)
        clock.now = 10.0
        outcome = policy.poll()
        assert not outcome.ok and said in outcome.message, outcome.message
        assert len(vehicle.transfers) == 1 and outcome.report.refusals == ()


def test_cancelled_while_waiting_to_upload_again_sends_nothing_more():
    vehicle, clock, policy = _retrying_policy()
    vehicle.transfers[0].finish("denied")
    assert policy.poll() is None
    policy.cancel()
    clock.now = 5.0
    outcome = policy.poll()
    assert not outcome.ok and "stopped before sending it again" in outcome.message
    assert len(vehicle.transfers) == 1
