"""Defence in depth on the real autopilots (issue 20): the executive gives the autopilot the mission's fence and
turns it on; killed with -9 mid-survey, it can do nothing more, and a ground station then sends the vehicle
beyond the fence. The autopilot itself acts (ArduCopter FENCE_ACTION, PX4 GF_ACTION: RTL) and the vehicle comes
down at home. With ``autopilot_fence: off`` the same command flies it out and it stays there."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import pytest

from executive.mission.geodesy import distance_m
from tests.conftest import ROOT
from tests.sitl.conftest import HOME

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]

RADIUS_M = 120.0
MISSION = """name: tight fence
tree: {tree}
pois: [[-30.0722, -51.1190], [-30.0714, -51.1190], [-30.0714, -51.1200]]
autopilot_fence: {mode}
parameters: {{altitude_m: 20, end: rtl, max_distance_m: {radius}, max_altitude_m: 60}}
"""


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


def _watch(gs, seconds: float, until) -> tuple[float, object]:
    """Until ``until(position, heartbeat)``: the farthest from home seen, and the last position."""
    farthest, pos = 0.0, None
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pos, hb = gs.latest.get("GLOBAL_POSITION_INT"), gs.latest.get("HEARTBEAT")
        if pos is not None:
            farthest = max(farthest, distance_m(HOME[0], HOME[1], pos.lat / 1e7, pos.lon / 1e7))
            if hb is not None and until(pos, hb):
                break
        time.sleep(0.05)
    return farthest, pos


def _disarmed(pos, hb) -> bool:
    return not hb.base_mode & 128 and pos.relative_alt < 1000


def test_with_the_executive_dead_the_autopilots_own_fence_brings_the_vehicle_home(autopilot, ground_station,
                                                                                 tmp_path):
    _fly_then_kill(autopilot, tmp_path, "enable")
    gs = ground_station(autopilot)
    target = _east(2.5 * RADIUS_M)
    assert gs.reposition(*target, 20) == 0
    farthest, pos = _watch(gs, 150, _disarmed)
    assert pos is not None and _disarmed(pos, gs.latest["HEARTBEAT"]), "the vehicle did not come down"
    assert RADIUS_M < farthest < 2 * RADIUS_M, farthest  # it crossed the fence, and turned back long before
    assert distance_m(HOME[0], HOME[1], pos.lat / 1e7, pos.lon / 1e7) < 10


def test_with_autopilot_fence_off_the_same_command_flies_it_out_and_it_stays(autopilot, ground_station, tmp_path):
    _fly_then_kill(autopilot, tmp_path, "off")
    gs = ground_station(autopilot)
    target = _east(2.5 * RADIUS_M)
    assert gs.reposition(*target, 20) == 0

    def there(pos, hb) -> bool:
        return distance_m(target[0], target[1], pos.lat / 1e7, pos.lon / 1e7) < 10

    farthest, pos = _watch(gs, 90, there)
    assert pos is not None and there(pos, None), farthest
    time.sleep(2)
    pos = gs.latest["GLOBAL_POSITION_INT"]
    assert distance_m(target[0], target[1], pos.lat / 1e7, pos.lon / 1e7) < 10 and pos.relative_alt > 10_000
