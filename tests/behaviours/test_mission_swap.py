"""MissionSwap on the fake vehicle: the new mission uploaded and read back, the old one put back when the new one
fails (refused, timed out, read back different), and said when neither is on board."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from behaviours.mission_swap import MissionSwap, Swapped, SwapResult
from executive.autopilots.registry import flavour_for
from executive.autopilots.storage import stored_form
from executive.mavlink.mission_items import MissionItem
from executive.mavlink.mission_transfer import DEFAULT_TIMEOUTS
from tests.fakes import Autopilot, FakeVehicle


def _items(n: int, alt: float) -> list[MissionItem]:
    return [MissionItem(mavlink.MAV_CMD_NAV_WAYPOINT, x=-300_700_000 + k, y=-511_200_000, z=alt) for k in range(n)]


OLD, NEW = _items(4, 30.0), _items(6, 40.0)


def _read_back(items: list[MissionItem]) -> list[MissionItem]:
    storage = flavour_for(Autopilot.ARDUPILOT).storage
    return [stored_form(it, storage) for it in items]


def _answer(vehicle: FakeVehicle, swap: MissionSwap, upload: str = "accepted",
            read_back: list[MissionItem] | None = None) -> SwapResult | None:
    """The upload under way answered with ``upload``; if accepted, read back as ``read_back`` (its own items)."""
    transfer = vehicle.transfers[-1]
    assert transfer.kind.name == "UPLOAD"
    transfer.finish(upload)
    done = swap.poll()
    if done is not None or upload != "accepted":
        return done
    vehicle.transfers[-1].finish(items=_read_back(transfer.items) if read_back is None else read_back)
    return swap.poll()


def test_the_new_mission_uploaded_and_read_back_is_on_board():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    assert vehicle.sent == [("upload", 6)] and swap.note == "uploading 6 items" and swap.poll() is None
    assert _answer(vehicle, swap) == SwapResult(Swapped.NEW)
    assert vehicle.sent == [("upload", 6), ("download",)]
    assert swap.poll() == SwapResult(Swapped.NEW)  # the same on every later call, nothing sent again
    assert len(vehicle.transfers) == 2


def test_a_new_mission_refused_puts_the_old_one_back():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    assert _answer(vehicle, swap, "no_space") is None
    restore = vehicle.transfers[-1]
    assert restore.items == OLD and swap.restoring and swap.note == "restoring the mission"
    done = _answer(vehicle, swap)
    assert done is not None and done.swapped is Swapped.OLD and done.restore_error == ""
    assert done.why.startswith("the new mission did not go up: upload failed: no_space"), done.why
    assert [s[0] for s in vehicle.sent] == ["upload", "upload", "download"]


def test_a_new_mission_read_back_different_puts_the_old_one_back():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    assert _answer(vehicle, swap, read_back=_read_back(NEW[:5])) is None
    assert vehicle.transfers[-1].items == OLD
    done = _answer(vehicle, swap)
    assert done is not None and done.swapped is Swapped.OLD and "read-back differs" in done.why, done


def test_an_upload_timed_out_then_a_restore_timed_out_leaves_neither_and_says_both():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    assert _answer(vehicle, swap, "timeout") is None  # no item asked for: nothing to read back, the old goes up
    assert vehicle.transfers[-1].items == OLD
    done = _answer(vehicle, swap, "timeout")
    assert done is not None and done.swapped is Swapped.NEITHER
    assert done.why.startswith("the new mission did not go up: upload failed: timeout"), done.why
    assert done.restore_error.startswith("upload failed: timeout"), done.restore_error


def test_a_restore_refused_leaves_neither():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    _answer(vehicle, swap, "no_space")
    done = _answer(vehicle, swap, "invalid_sequence")
    assert done is not None and done.swapped is Swapped.NEITHER and "invalid_sequence" in done.restore_error, done


def test_put_back_uploads_only_the_old_mission_with_the_reason_given():
    vehicle = FakeVehicle()
    swap = MissionSwap.put_back(vehicle, OLD, "the vehicle did not go on to item 2", DEFAULT_TIMEOUTS)
    assert vehicle.sent == [("upload", 4)] and vehicle.transfers[-1].items == OLD and swap.restoring
    assert _answer(vehicle, swap) == SwapResult(Swapped.OLD, "the vehicle did not go on to item 2")


def test_without_verify_nothing_is_read_back():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS, verify=False)
    vehicle.transfers[-1].finish()
    assert swap.poll() == SwapResult(Swapped.NEW) and vehicle.sent == [("upload", 6)]


def test_cancel_stops_the_transfer_under_way_the_restore_too():
    vehicle = FakeVehicle()
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    _answer(vehicle, swap, "no_space")
    restore = vehicle.transfers[-1]
    swap.cancel()
    assert restore.cancelled and vehicle.sent[-1] == ("cancel", restore.kind)


def test_not_in_control_nothing_is_sent_and_neither_is_said():
    vehicle = FakeVehicle()
    vehicle.relinquish("the pilot took over")
    swap = MissionSwap(vehicle, OLD, NEW, DEFAULT_TIMEOUTS)
    assert swap.poll() is None and swap.restoring  # the old one is asked for next
    done = swap.poll()
    assert done is not None and done.swapped is Swapped.NEITHER and "not in control" in done.restore_error
    assert vehicle.sent == [("relinquish",)]
