"""One contract, two vehicles: the leaves' tests use ``FakeVehicle`` (executive/tree/testing.py) in place of the
real ``Vehicle``, so the fake must keep the real one's rules. Each case below runs against both: the fake, whose
requests the case answers itself, and the real Vehicle over a link to the simulator (ArduCopter and PX4
personalities), whose requests the autopilot answers."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest

from executive.autopilots.identity import Autopilot
from executive.mavlink.commands import CommandResult
from executive.mavlink.link import MavlinkLink
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.mission_transfer import TransferResult
from executive.mavlink.parameters import ParamResult
from executive.tree.testing import FakeVehicle
from executive.vehicle.interface import VehicleInterface

Answer = Callable[[Any], CommandResult | None]  # waits for (or gives) a request's answer; its result


def _wait(check: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if check():
            return True
        time.sleep(0.01)
    return check()


def _fake(autopilot: Autopilot) -> Iterator[tuple[VehicleInterface, Answer]]:
    vehicle = FakeVehicle(autopilot)

    def answer(req: Any) -> CommandResult | None:
        if not req.finished:
            req.finish(CommandResult.ACCEPTED)
        return req.result

    yield vehicle, answer


def _real(autopilot: Autopilot) -> Iterator[tuple[VehicleInterface, Answer]]:
    from executive.sim.process import SimProcess
    from executive.vehicle.mavlink_vehicle import Vehicle
    sim = SimProcess(["--speedup", "10", "--autopilot", autopilot.value])
    link = MavlinkLink(LinkConfig(url=sim.url))
    try:
        link.open()
        assert link.wait_autopilot(10), "no HEARTBEAT from the simulator"
        vehicle = Vehicle(link)

        def answer(req: Any) -> CommandResult | None:
            assert _wait(lambda: req.finished, 10), f"{req.name}: no answer"
            return req.result

        yield vehicle, answer
    finally:
        link.close()
        sim.stop()


@pytest.fixture(params=[
    pytest.param((_fake, Autopilot.ARDUPILOT), id="fake-ardupilot"),
    pytest.param((_fake, Autopilot.PX4), id="fake-px4"),
    pytest.param((_real, Autopilot.ARDUPILOT), id="simulator-ardupilot", marks=pytest.mark.slow),
    pytest.param((_real, Autopilot.PX4), id="simulator-px4", marks=pytest.mark.slow),
])
def vehicle(request: pytest.FixtureRequest) -> Iterator[tuple[VehicleInterface, Answer]]:
    make, autopilot = request.param
    yield from make(autopilot)


def test_a_mode_change_is_pending_until_answered_and_commanded_once_accepted(vehicle):
    v, answer = vehicle
    mode = v.modes.pause
    assert v.mode_state() == (None, None)
    req = v.set_mode(mode)
    assert v.mode_state()[1] == mode or req.finished  # pending until its COMMAND_ACK (or already answered)
    result = answer(req)
    assert req.finished and v.mode_state() == ((mode if req.accepted else None), None), result


def test_a_mode_the_heartbeat_shows_its_answer_lost_is_the_commanded_one(vehicle):
    # Campaign seed 1, flight 140: GUIDED and AUTO each shown by the HEARTBEAT, no COMMAND_ACK: no mode commanded,
    # and PilotOverride (which watches against the commanded mode) never saw ArduCopter's EKF failsafe LAND.
    v, _ = vehicle
    req = v.set_mode(v.modes.mission)
    v.mode_shown(v.modes.mission)
    assert v.mode_state() == (v.modes.mission, None)
    assert req.finished or v.mode_state()[1] is None


def test_a_mode_this_autopilot_does_not_have_is_refused_unsupported_and_nothing_is_pending(vehicle):
    v, _ = vehicle
    req = v.set_mode("WARP")
    assert req.finished and not req.accepted and req.result == CommandResult.UNSUPPORTED
    assert v.mode_state() == (None, None)


def test_a_refused_mode_change_leaves_the_pending_one_pending(vehicle):
    v, answer = vehicle
    first = v.set_mode(v.modes.pause)
    v.set_mode("WARP")
    if not first.finished:
        assert v.mode_state()[1] == v.modes.pause
    answer(first)
    assert v.mode_state() == ((v.modes.pause if first.accepted else None), None)


def test_after_relinquish_every_command_and_transfer_is_refused_not_in_control(vehicle):
    v, _ = vehicle
    assert v.in_control
    v.relinquish("pilot took over")
    v.relinquish("a second reason")
    assert not v.in_control and v.relinquished_reason == "pilot took over"
    for req in (v.arm(), v.disarm(), v.set_mode(v.modes.pause), v.start_mission(), v.request_message(242),
                v.command(176, 1, 4, 0)):
        assert req.finished and not req.accepted and req.result == CommandResult.NOT_IN_CONTROL, req.name
    assert v.set_mission_current(1) is False
    upload, download = v.upload_mission([]), v.download_mission()
    assert upload.finished and upload.outcome == TransferResult.NOT_IN_CONTROL
    assert download.finished and download.outcome == TransferResult.NOT_IN_CONTROL
    refused = v.parameter("BATT_LOW_VOLT", 10.5)
    assert refused.finished and refused.result == ParamResult.NOT_IN_CONTROL
    read = v.parameter("BATT_LOW_VOLT")  # reading still goes on: it commands nothing
    assert read.result != ParamResult.NOT_IN_CONTROL
    read.cancel()
    assert v.mode_state() == (None, None)
