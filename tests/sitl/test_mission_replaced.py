"""The mission replaced from another ground station (issue 31, item 5), on the real autopilots: while the survey
flies, an operator on the autopilot's other link uploads a mission of their own and sets its item 1, as
QGroundControl would. The executive sends nothing after that, stops counting PoIs against its own plan, watches
the landing, and ends ``mission_replaced`` (exit 4), saying what showed it."""

from __future__ import annotations

import json
import math
import time

import pytest

from tests.conftest import ROOT
from tests.sitl.conftest import HOME, start_bt_exec, summary_of
from tests.sitl.test_flights import _wait_mission_item, acting, first_poi_seq

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]


def _north(metres: float, east: float = 0.0) -> tuple[float, float]:
    return HOME[0] + metres / 111_195.0, HOME[1] + east / (111_195.0 * math.cos(math.radians(HOME[0])))


def test_a_mission_uploaded_from_another_ground_station_ends_the_run_mission_replaced(
        autopilot, ground_station, tmp_path):
    relay = autopilot.relay()
    log = tmp_path / "flight.jsonl"
    proc = start_bt_exec("run", str(ROOT / "missions" / "survey.yaml"), "--connect", relay.url, "--json",
                         "--log", str(log), "--tlog", str(tmp_path / "flight.tlog"))
    try:
        gcs = ground_station(autopilot)
        _wait_mission_item(log, first_poi_seq(autopilot) + 2, proc)
        theirs = [(*_north(-60, -40), 30.0), (*_north(-90, 20), 30.0)]
        replaced = time.monotonic()
        assert gcs.upload_mission(theirs, home_slot=autopilot.kind == "arducopter") == 0
        gcs.set_current(1)
        code, summary, err = summary_of(proc, timeout=240)
    finally:
        relay.close()
    _dump(tmp_path, autopilot)
    print("SUMMARY", summary["reason"], summary["pois_reached"])
    assert code == 4 and summary["result"] == "mission_replaced", f"{summary}\n{err[-4000:]}"
    assert summary["reason"].startswith("mission_replaced: "), summary["reason"]
    after = acting(relay, replaced + 0.5)
    assert after == [], [m.to_dict() for m in after]
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert not lines[-1].get("telemetry", {}).get("armed", False)


def _dump(tmp_path, autopilot) -> None:
    from executive.mavlink.mavutil_v2 import mavutil
    tlog = mavutil.mavlink_connection(str(tmp_path / "flight.tlog"))
    last = None
    while True:
        m = tlog.recv_match(type=["MISSION_CURRENT", "STATUSTEXT", "MISSION_ITEM_REACHED", "MISSION_ACK"])
        if m is None:
            break
        d = m.to_dict()
        key = str(d)
        if key != last:
            print(autopilot.kind, f"{m._timestamp:.1f}", d, getattr(m, "_payload", b"") and m.get_msgbuf().hex())
        last = key
