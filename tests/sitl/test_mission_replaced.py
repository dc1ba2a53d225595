"""The mission replaced from another ground station (issue 31, item 5), on the real autopilots: while the survey
flies, an operator on the autopilot's other link uploads a mission of their own and sets its item 1, as
QGroundControl would. The executive sends nothing after that, stops counting PoIs against its own plan, watches
the landing, and ends ``mission_replaced`` (exit 4), saying what showed it.

Measured (the executive's --tlog): ArduCopter 4.1 SITL says nothing of the other link's upload on ours (its
"Flight plan received" and MISSION_ACK go to the uploader only, and MISSION_CURRENT has no total); its current
item went from 4 to 1. PX4 1.17 SITL's MISSION_CURRENT went from seq 3, total 12, mission_state 3 (active) to
seq 1, total 3, mission_state 5, mission_mode 2, its mission_id (an extension this pymavlink does not decode)
from 0x6eb916d3 to 0xf183037c; no STATUSTEXT and no MISSION_ACK on ours."""

from __future__ import annotations

import json
import math
import time

import pytest

from tests.conftest import ROOT
from tests.sitl.conftest import HOME, Px4, Sitl, _running, start_bt_exec, summary_of
from tests.sitl.test_flights import _wait_mission_item, acting, first_poi_seq

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]


@pytest.fixture(params=["arducopter", "px4"])
def autopilot(request, tmp_path):
    # PX4 at speed-up 5, not 10: its GCS link and ours both stream (~370 and ~410 messages a simulated second),
    # and on a loaded machine at 10 our read-back and MISSION_START timed out before the mission flew.
    yield from _running(Sitl(tmp_path) if request.param == "arducopter" else Px4(tmp_path, speedup=5))


def _north(metres: float, east: float = 0.0) -> tuple[float, float]:
    return HOME[0] + metres / 111_195.0, HOME[1] + east / (111_195.0 * math.cos(math.radians(HOME[0])))


def test_a_mission_uploaded_from_another_ground_station_ends_the_run_mission_replaced(
        autopilot, ground_station, tmp_path):
    relay = autopilot.relay()
    log = tmp_path / "flight.jsonl"
    proc = start_bt_exec("run", str(ROOT / "missions" / "survey.yaml"), "--connect", relay.url, "--json",
                         "--log", str(log), "--tlog", str(tmp_path / "flight.tlog"))
    try:
        # Connected once the survey flies: ArduCopter opens SERIAL1 only once a client is on SERIAL0.
        _wait_mission_item(log, first_poi_seq(autopilot) + 1, proc)
        gcs = ground_station(autopilot)
        theirs = [(*_north(-60, -40), 30.0), (*_north(-90, 20), 30.0)]
        replaced = time.monotonic()
        assert gcs.upload_mission(theirs, home_slot=autopilot.kind == "arducopter") == 0
        gcs.set_current(1)
        code, summary, err = summary_of(proc, timeout=240)
    finally:
        relay.close()
    assert code == 4 and summary["result"] == "mission_replaced", f"{summary}\n{err[-4000:]}"
    assert summary["reason"].startswith("mission_replaced: "), summary["reason"]
    after = acting(relay, replaced + 0.5)
    assert after == [], [m.to_dict() for m in after]
    # Watched to the ground (the other station's RTL), its PoIs counted up to the replacement only.
    assert "Watch the replaced mission until landed done (on the ground, disarmed)" in err, err[-3000:]
    assert 0 < summary["pois_reached"] < 10, summary
    telemetry: dict = {}
    for line in log.read_text().splitlines():
        telemetry.update(json.loads(line).get("telemetry", {}))
    assert telemetry["armed"] is False
