"""MAVLink 2 signing against ArduPilot's own implementation (ArduCopter SITL).

The key goes to ArduCopter as ArduPilot expects it, with SETUP_SIGNING (``bt-exec setup-signing``, as MAVProxy's
``signing setup``); the survey is then flown signed. ArduCopter still answers unsigned messages on SERIAL0 (it
treats it as USB), so it is the executive's own refusal of unsigned input that protects this link.
"""

from __future__ import annotations

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from tests.conftest import ROOT
from tests.sitl.conftest import bt_exec, short_survey

pytestmark = [pytest.mark.sitl, pytest.mark.timeout(300)]


def _frames(tlog, key):
    """Every packet of a .tlog, parsed by a pymavlink that takes only what verifies with ``key``."""
    from executive.mavlink.signing import enable
    log = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    enable(log.mav, key)
    log.mav.signing.timestamp = 0  # a log is read later: its streams are older than now
    good, bad = [], []
    while True:
        m = log.recv_msg()
        if m is None:
            break
        (bad if m.get_type() == "BAD_DATA" else good).append(m)
    return good, bad


def test_the_survey_flies_signed_on_arducopter_after_setup_signing(arducopter, tmp_path):
    from executive.mavlink.signing import read_key
    key_file = tmp_path / "fleet.key"
    key_file.write_text("correct horse battery staple\n")
    code, _, err = bt_exec("setup-signing", "--connect", arducopter.url, "--signing-key", str(key_file))
    assert code == 0, err[-2000:]

    tlog = tmp_path / "flight.tlog"
    code, summary, err = bt_exec("run", str(short_survey(tmp_path)), "--connect", arducopter.url,
                                 "--signing-key", str(key_file), "--tlog", str(tlog), "--json")
    assert code == 0 and summary["result"] == "completed", f"{summary}\n{err[-3000:]}"
    assert summary["pois_reached"] == summary["pois_total"] == 3
    assert summary["signing"]["verified"] > 1000 and summary["signing"]["bad_signature"] == 0

    # Every packet the executive sent, and every one it took from ArduCopter, verifies with the key.
    good, bad = _frames(tlog, read_key(key_file))
    assert not bad, [m.reason for m in bad[:5]]
    ours = [m for m in good if m.get_srcComponent() == mavutil.mavlink.MAV_COMP_ID_ONBOARD_COMPUTER]
    theirs = [m for m in good if m.get_srcSystem() == 1 and m.get_srcComponent() == 1]
    assert len(ours) > 20 and len(theirs) > 1000
    assert all(m._signed for m in good)
    assert {m.get_type() for m in ours} >= {"COMMAND_LONG", "MISSION_COUNT", "MISSION_ITEM_INT", "HEARTBEAT"}


def test_a_wrong_key_on_arducopter_is_no_link_and_says_signing_failed(arducopter, tmp_path):
    theirs, ours = tmp_path / "autopilot.key", tmp_path / "ours.key"
    theirs.write_text("the autopilot's key\n")
    ours.write_text("another key\n")
    code, _, err = bt_exec("setup-signing", "--connect", arducopter.url, "--signing-key", str(theirs))
    assert code == 0, err[-2000:]
    code, _summary, err = bt_exec("upload", str(ROOT / "missions" / "survey.yaml"), "--connect", arducopter.url,
                                 "--signing-key", str(ours), "--connect-timeout", "5", "--json")
    assert code == 3, err[-2000:]
    assert "signing failed" in err and "does not verify with this key" in err
