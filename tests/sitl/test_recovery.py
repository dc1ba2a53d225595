"""Aborts a person would have recovered, against the real ArduCopter: a vehicle its autopilot disarmed on the
ground before MISSION_START got through is armed again, and the mission flies."""

from __future__ import annotations

import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.sitl.faults import AutopilotTime, FaultRelay
from tests.sitl.conftest import bt_exec, short_survey

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]


class StartLost(FaultRelay):
    """The tapped relay, dropping what the executive sends for ``drop_s`` wall seconds from its first
    MAV_CMD_MISSION_START on: as a lossy radio did on campaign seed 3's flight 1 (17 % loss), for long enough
    that ArduCopter's DISARM_DELAY (10 s of its time, 1 s of the wall's at speed-up 10) disarms it first."""

    def __init__(self, upstream_port: int, drop_s: float) -> None:
        self.drop_s = drop_s
        self.first_start: float | None = None
        super().__init__(upstream_port, AutopilotTime(1.0), [], 0, tap=True)

    def _drops(self, msg, from_autopilot: bool) -> bool:
        if from_autopilot:
            return False
        now = time.monotonic()
        if msg.get_type() == "COMMAND_LONG" and msg.command == mavlink2.MAV_CMD_MISSION_START \
                and self.first_start is None:
            self.first_start = now
        return self.first_start is not None and now - self.first_start < self.drop_s


def test_a_vehicle_disarmed_before_mission_start_got_through_is_armed_again_and_flies(arducopter, tmp_path):
    relay = StartLost(arducopter.base, drop_s=1.5)
    log = tmp_path / "flight.jsonl"
    try:
        code, summary, err = bt_exec("run", str(short_survey(tmp_path)), "--connect", relay.url,
                                     "--json", "--log", str(log))
    finally:
        relay.close()
    assert relay.first_start is not None
    assert "vehicle disarmed before the mission started" in err and "arming again (1 of 2)" in err, err[-3000:]
    assert code == 0, f"{summary}\n{err[-3000:]}"
    assert summary["result"] == "completed" and summary["pois_reached"] == summary["pois_total"]
    armed_again = [m for m in relay.messages(after=relay.first_start, kinds=("COMMAND_LONG",), delivered_only=True)
                   if m.command == mavlink2.MAV_CMD_COMPONENT_ARM_DISARM and m.param1 == 1]
    assert armed_again  # the ARM that came after the first MISSION_START
