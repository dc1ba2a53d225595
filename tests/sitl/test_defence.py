"""Defence in depth on the real autopilots (issue 20): the executive gives the autopilot the mission's fence and
turns it on, and is then killed with -9 mid-survey. A ground station's "fly here" beyond the fence is refused by
the autopilot itself (measured: ArduCopter answers MAV_RESULT_FAILED; PX4 answers ACCEPTED, says "Reposition is
outside geofence" and holds where it is). On ArduCopter, pushed out by velocity setpoints in GUIDED, its
avoidance stops the vehicle at the fence; with avoidance off it breaks the fence and FENCE_ACTION (RTL) brings it
down at home. With ``autopilot_fence: off`` the same "fly here" flies it out, and it stays there.

Not shown on PX4: a breach and GF_ACTION (velocity setpoints in OFFBOARD did not move it, and with the fence off
DO_REPOSITION was accepted, AUTO.LOITER entered, and the vehicle stayed), so PX4 is held to the refusal only."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.mission.geodesy import distance_m
from tests.conftest import ROOT
from tests.sitl.conftest import HOME

M = mavutil.mavlink
pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]

RADIUS_M = 120.0
MISSION = """name: tight fence
tree: {tree}
pois: [[-30.0722, -51.1191], [-30.0716, -51.1191], [-30.0716, -51.1200]]
autopilot_fence: {mode}
parameters: {{altitude_m: 20, end: rtl, max_distance_m: {radius}, max_altitude_m: 60}}
"""
VELOCITY_ONLY = 0b0000_1101_1100_0111  # SET_POSITION_TARGET_LOCAL_NED type_mask: vx, vy, vz used; yaw rate ignored


def _east(metres: float) -> tuple[float, float]:
    return HOME[0], HOME[1] + metres / (111_195.0 * math.cos(math.radians(HOME[0])))


def _fly_then_kill(autopilot, tmp_path, mode: str) -> None:
    mission = tmp_path / "tight.yaml"
    mission.write_text(MISSION.format(tree=ROOT / "trees" / "survey.yaml", mode=mode, radius=RADIUS_M))
    log = tmp_path / "run.jsonl"
    run = subprocess.Popen([sys.executable, "-m", "executive.cli", "run", str(mission), "--connect", autopilot.url,
                            "--log", str(log)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    end = time.monotonic() + 120
    while time.monotonic() < end and not (log.exists() and "1/3 PoIs reached" in log.read_text()):
        assert run.poll() is None, log.read_text()[-3000:] if log.exists() else "no log"
        time.sleep(0.1)
    assert "1/3 PoIs reached" in log.read_text(), log.read_text()[-3000:]
    os.kill(run.pid, signal.SIGKILL)
    run.wait(10)


def _station(autopilot, ground_station):
    gs = ground_station(autopilot)
    if autopilot.kind == "arducopter":  # ArduPilot streams to a GCS only what it asks for
        gs.request_stream(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10)
    end = time.monotonic() + 10
    while "GLOBAL_POSITION_INT" not in gs.latest and time.monotonic() < end:
        time.sleep(0.05)
    return gs


def _from_home(gs) -> float:
    pos = gs.latest["GLOBAL_POSITION_INT"]
    return distance_m(HOME[0], HOME[1], pos.lat / 1e7, pos.lon / 1e7)


def _watch(gs, seconds: float, until) -> float:
    """Until ``until()``: the farthest from home seen."""
    farthest = 0.0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        farthest = max(farthest, _from_home(gs))
        if until():
            break
        time.sleep(0.05)
    return farthest


def _down_and_disarmed(gs) -> bool:
    hb, pos = gs.latest["HEARTBEAT"], gs.latest["GLOBAL_POSITION_INT"]
    return not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED and pos.relative_alt < 1000


def _push_east(gs, stop: threading.Event, mps: float = 8.0) -> None:
    """GUIDED, then velocity setpoints east at 10 Hz, as an offboard controller sends them."""
    assert gs.set_mode("GUIDED") == 0
    while not stop.wait(0.1):
        gs.conn.mav.set_position_target_local_ned_send(0, *gs.target, M.MAV_FRAME_LOCAL_NED, VELOCITY_ONLY, 0, 0, 0,
                                                       0, mps, 0, 0, 0, 0, 0, 0)


def test_with_the_executive_dead_px4_refuses_to_be_sent_beyond_its_fence(px4, ground_station, tmp_path):
    _fly_then_kill(px4, tmp_path, "enable")
    gs = _station(px4, ground_station)
    assert gs.reposition(*_east(2.5 * RADIUS_M), 20) == M.MAV_RESULT_ACCEPTED
    # Said while the command is handled, before its COMMAND_ACK: read from every text the station saw.
    end = time.monotonic() + 5
    while not any("outside geofence" in t for t in gs.texts) and time.monotonic() < end:
        time.sleep(0.05)
    assert any("outside geofence" in t for t in gs.texts), list(gs.texts)
    assert _watch(gs, 3, lambda: False) < RADIUS_M


def test_with_the_executive_dead_arducopter_refuses_then_its_fence_action_brings_a_vehicle_pushed_out_home(
        arducopter, ground_station, tmp_path):
    _fly_then_kill(arducopter, tmp_path, "enable")
    gs = _station(arducopter, ground_station)
    assert gs.reposition(*_east(2.5 * RADIUS_M), 20) == M.MAV_RESULT_FAILED  # a destination beyond the fence
    # Pushed by velocity, its avoidance (AVOID_ENABLE, on for fences by default) stops it at the fence
    # (measured: 118 m of 120); with avoidance off (standing in for wind, or a bad setting) it breaks through
    # and FENCE_ACTION acts.
    stop = threading.Event()
    pusher = threading.Thread(target=_push_east, args=(gs, stop), daemon=True)
    pusher.start()
    held = _watch(gs, 8, lambda: False)
    stop.set()
    pusher.join(5)
    assert held < RADIUS_M + 2, held
    assert gs.set_param("AVOID_ENABLE", 0) == 0
    stop = threading.Event()
    pusher = threading.Thread(target=_push_east, args=(gs, stop), daemon=True)
    pusher.start()
    try:
        farthest = _watch(gs, 150, lambda: _down_and_disarmed(gs) and _from_home(gs) < 10)
    finally:
        stop.set()
        pusher.join(5)
    assert _down_and_disarmed(gs), f"not down: {_from_home(gs):.0f} m from home, farthest {farthest:.0f} m"
    assert RADIUS_M < farthest < 2 * RADIUS_M, farthest  # it broke the fence, and was turned back
    assert _from_home(gs) < 10


def test_with_autopilot_fence_off_the_same_command_flies_it_out_and_it_stays(arducopter, ground_station, tmp_path):
    _fly_then_kill(arducopter, tmp_path, "off")
    gs = _station(arducopter, ground_station)
    target = _east(2.5 * RADIUS_M)
    assert gs.reposition(*target, 20) == 0

    def there() -> bool:
        pos = gs.latest["GLOBAL_POSITION_INT"]
        return distance_m(target[0], target[1], pos.lat / 1e7, pos.lon / 1e7) < 10

    farthest = _watch(gs, 90, there)
    assert there(), farthest
    time.sleep(2)
    assert there() and gs.latest["GLOBAL_POSITION_INT"].relative_alt > 10_000
