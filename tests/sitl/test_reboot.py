"""ArduCopter rebooted under the executive before take-off: the reboot is seen by its time since boot, the streams
it forgot are asked for again, and the survey flies (the simulator's reboot fault is held to this)."""

from __future__ import annotations

import time

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from tests.conftest import ROOT
from tests.sitl.conftest import short_survey, start_bt_exec, summary_of

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]
M = mavutil.mavlink


def test_a_reboot_before_take_off_is_seen_and_the_survey_flies(arducopter, tmp_path):
    proc = start_bt_exec("run", str(short_survey(tmp_path)), "--connect", arducopter.url, "--json",
                         "--log", str(tmp_path / "flight.jsonl"))
    gcs = None
    try:
        time.sleep(2.0)  # the executive on SERIAL0 and waiting for the GPS (40 s of SITL's, 4 of ours)
        gcs = mavutil.mavlink_connection(arducopter.gcs_url, source_system=255, source_component=190)
        assert gcs.wait_heartbeat(timeout=10) is not None
        gcs.mav.command_long_send(1, 1, M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
        assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED
        code, summary, err = summary_of(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        if gcs is not None:  # only now: this build of SITL panics on a short write to a port closed under it
            gcs.close()
    # SITL re-executes itself (its TCP ports close and open again: the link reconnects); a Pixhawk on a serial
    # line is silent for its boot. Either way its time since boot goes back.
    assert code == 0 and summary["result"] == "completed" and summary["pois_reached"] == 3, err[-3000:]
    assert summary["autopilot_reboots"] == 1, summary
    assert "the autopilot rebooted (its time since boot went back to" in err


def test_a_px4_power_cycle_before_take_off_is_seen_and_the_survey_flies(px4, tmp_path):
    # The whole survey: its route's planning is what leaves PX4 the time to come back before the upload (with three
    # PoIs the power cycle fell in the upload once, and the run ended on the link lost there).
    proc = start_bt_exec("run", str(ROOT / "missions" / "survey.yaml"), "--connect", px4.url, "--json",
                         "--log", str(tmp_path / "flight.jsonl"))
    try:
        deadline = time.monotonic() + 30
        log = tmp_path / "flight.jsonl"
        while not (log.exists() and '"WaitStandby"' in log.read_text()):  # the executive hears PX4 and waits
            assert time.monotonic() < deadline and proc.poll() is None, "the executive never started waiting"
            time.sleep(0.2)
        px4.power_cycle()
        code, summary, err = summary_of(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    # The executive listens on PX4's Onboard link (udpin): the new PX4 sends there again, with its time since boot
    # back near zero, and it forgot the streams the executive had asked for.
    assert code == 0 and summary["result"] == "completed" and summary["pois_reached"] == 10, err[-3000:]
    assert summary["autopilot_reboots"] == 1, summary
    assert "the autopilot rebooted (its time since boot went back to" in err
    print("\n".join(line for line in err.splitlines() if "link" in line or "reboot" in line))
