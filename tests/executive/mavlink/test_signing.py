"""MAVLink 2 signing (issue 13): the key file, a signed flight, a wrong key, and a spoofer without the key.

The simulator signs with its own code (``executive/sim``'s ``--signing-key``); both ends use pymavlink's
MAVLinkSigning, as ArduPilot's SITL does in tests/sitl/test_signing.py.
"""

import hashlib
import json
import subprocess
import sys

import pytest

from executive.mavlink.signing import SigningKeyError, read_key
from tests.conftest import ROOT, read_trace


def test_a_32_byte_file_is_the_key_and_anything_else_a_passphrase_hashed_as_mavproxy_does(tmp_path):
    raw = tmp_path / "raw.key"
    raw.write_bytes(bytes(range(32)))
    assert read_key(raw) == bytes(range(32))
    phrase = tmp_path / "phrase.txt"
    phrase.write_text("correct horse battery staple\n")
    # MAVProxy's `signing setup PASSPHRASE`: the key is the SHA-256 of the passphrase.
    assert read_key(phrase) == hashlib.sha256(b"correct horse battery staple").digest()


@pytest.mark.parametrize("content, expect", [
    (b"", "expected a 32-byte key or a passphrase on one line"),
    (b"two\nlines\n", "expected a 32-byte key or a passphrase on one line"),
    (bytes(range(200, 231)), "31 bytes that are not text"),
])
def test_a_key_file_that_is_neither_is_refused_with_its_name(tmp_path, content, expect):
    bad = tmp_path / "bad.key"
    bad.write_bytes(content)
    with pytest.raises(SigningKeyError, match=expect) as info:
        read_key(bad)
    assert str(bad) in str(info.value)


def test_a_bad_key_file_is_exit_2_before_anything_connects(tmp_path):
    bad = tmp_path / "bad.key"
    bad.write_bytes(b"")
    for argv in (["run", "missions/survey.yaml", "--sim"],
                 ["upload", "missions/survey.yaml", "--connect", "udpout:127.0.0.1:9"], ["sim"]):
        proc = subprocess.run([sys.executable, "-m", "executive.cli", *argv, "--signing-key", str(bad)],
                              capture_output=True, text=True, cwd=ROOT, timeout=30)
        assert proc.returncode == 2 and f"{bad}:1: expected a 32-byte key" in proc.stderr, (argv, proc.stderr)


def _key(tmp_path, name, phrase):
    path = tmp_path / name
    path.write_text(phrase + "\n")
    return path


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_the_survey_flies_signed_every_message_both_ways(tmp_path):
    key = _key(tmp_path, "fleet.key", "correct horse battery staple")
    trace = tmp_path / "sim.jsonl"
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", "missions/survey.yaml", "--sim",
                           "--speedup", "50", "--signing-key", str(key), "--sim-trace", str(trace), "--json", "-q"],
                          capture_output=True, text=True, cwd=ROOT, timeout=110)
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert proc.returncode == 0 and summary["result"] == "completed", (summary, proc.stderr[-2000:])
    s = summary["signing"]
    assert s["verified"] > 100 and s["bad_signature"] == 0 and s["unsigned"] == 0
    arrived = [r for r in read_trace(trace) if r.get("dir") == "in"]
    assert len(arrived) > 20 and all(r["signed"] and r["type"] != "BAD_DATA" for r in arrived)


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_a_wrong_key_is_no_link_exit_3_and_says_signing_failed(tmp_path):
    import yaml
    doc = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    doc["tree"], doc["pois"]["file"] = str(ROOT / "trees" / "survey.yaml"), str(ROOT / "missions" / "path.poi")
    doc.setdefault("connection", {})["connect_timeout_s"] = 4
    mission = tmp_path / "mission.yaml"
    mission.write_text(yaml.safe_dump(doc))
    theirs, ours = _key(tmp_path, "autopilot.key", "the autopilot's"), _key(tmp_path, "ours.key", "not the same")
    from executive.sim.process import SimProcess
    trace = tmp_path / "sim.jsonl"
    sim = SimProcess(["--signing-key", str(theirs), "--trace", str(trace), "--speedup", "10"])
    try:
        proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(mission), "--connect", sim.url,
                               "--signing-key", str(ours), "--json"], capture_output=True, text=True, cwd=ROOT,
                              timeout=50)
    finally:
        sim.stop()
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert proc.returncode == 3 and summary["result"] == "no_link", summary
    assert "signing failed" in summary["reason"] and "does not verify with this key" in summary["reason"]
    arrived = [r for r in read_trace(trace) if r.get("dir") == "in"]
    assert arrived and {r["type"] for r in arrived} == {"BAD_DATA"}  # the autopilot took nothing of ours


SPOOF = r"""
import socket, sys, threading, time
from pymavlink.dialects.v20 import ardupilotmega as M
from executive.mavlink import link

sent = {"unsigned": 0, "wrong key": 0}
stop = threading.Event()


def spoof(lk):
    lk.discovered.wait(30)
    port = lk._conn.port.getsockname()[1]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    class Out:
        def write(self, buf):
            s.sendto(buf, ("127.0.0.1", port))

    # Both claim to be the autopilot itself (sysid 1, compid 1): one unsigned, one signing with another key.
    unsigned, forged = M.MAVLink(Out(), srcSystem=1, srcComponent=1), M.MAVLink(Out(), srcSystem=1, srcComponent=1)
    forged.signing.secret_key, forged.signing.sign_outgoing = b"\x07" * 32, True
    forged.signing.timestamp = 10**13
    for m in (unsigned, forged):
        m.WIRE_PROTOCOL_VERSION = "2.0"
    while not stop.is_set():
        for name, m in (("unsigned", unsigned), ("wrong key", forged)):
            m.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                             M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED, 5,
                             M.MAV_STATE_CRITICAL)  # armed, in LOITER: a pilot override, were it believed
            m.sys_status_send(0, 0, 0, 0, 9000, 3000, 0, 0, 0, 0, 0, 0, 0)  # 0 % left: critical
            m.command_ack_send(M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_RESULT_DENIED, 0, 0, 1, 191)
            m.mission_ack_send(1, 191, M.MAV_MISSION_DENIED, 0)
            sent[name] += 4
        time.sleep(0.02)


original_open = link.MavlinkLink.open


def open_and_spoof(self, reader=True, port=None):
    original_open(self, reader, port)
    threading.Thread(target=spoof, args=(self,), daemon=True).start()


link.MavlinkLink.open = open_and_spoof
from executive.cli.main import main
code = main(["run", "missions/survey.yaml", "--sim", "--speedup", "50", "--json", "-q", "--signing-key", sys.argv[1]])
stop.set()
print("SPOOFED", sent["unsigned"], sent["wrong key"])
raise SystemExit(code)
"""


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_a_spoofer_posing_as_the_autopilot_without_the_key_changes_nothing(tmp_path):
    key = _key(tmp_path, "fleet.key", "correct horse battery staple")
    proc = subprocess.run([sys.executable, "-c", SPOOF, str(key)], capture_output=True, text=True, cwd=ROOT,
                          timeout=110)
    lines = proc.stdout.strip().splitlines()
    unsigned, forged = (int(v) for v in next(line for line in lines if line.startswith("SPOOFED")).split()[1:])
    summary = json.loads(next(line for line in lines if line.startswith("{")))
    assert unsigned > 500 and forged > 500
    assert proc.returncode == 0, (summary, proc.stderr[-1500:])
    assert summary["result"] == "completed" and summary["emergencies"] == []
    assert summary["pois_reached"] == summary["pois_total"] == 10
    s = summary["signing"]
    # Every spoofed message was dropped and counted (a few may still be in flight when the link closes).
    assert s["unsigned"] >= unsigned * 0.9 and s["bad_signature"] >= forged * 0.9, (s, unsigned, forged)


@pytest.mark.slow
@pytest.mark.timeout(60)
def test_setup_signing_gives_the_simulator_the_key_and_remove_takes_it_away(tmp_path):
    from executive.sim.process import SimProcess
    key = _key(tmp_path, "fleet.key", "correct horse battery staple")

    def bt(*argv):
        return subprocess.run([sys.executable, "-m", "executive.cli", *argv, "--connect", sim.url,
                               "--connect-timeout", "5"], capture_output=True, text=True, cwd=ROOT, timeout=30)

    sim = SimProcess(["--speedup", "10"])
    try:
        setup = bt("setup-signing", "--signing-key", str(key))
        assert setup.returncode == 0 and "signing set up" in setup.stdout, setup.stderr[-1500:]
        unsigned = bt("download", "-o", str(tmp_path / "a.waypoints"))  # no key now: nothing it sends is taken
        assert unsigned.returncode == 1 and "download failed: timeout" in unsigned.stdout + unsigned.stderr
        assert "the autopilot signs its messages and this link has no key" in unsigned.stderr
        signed = bt("download", "-o", str(tmp_path / "b.waypoints"), "--signing-key", str(key))
        assert signed.returncode == 0, signed.stderr[-1500:]
        removed = bt("setup-signing", "--remove", "--current-key", str(key))
        assert removed.returncode == 0 and "signing removed" in removed.stdout, removed.stderr[-1500:]
        again = bt("download", "-o", str(tmp_path / "c.waypoints"))
        assert again.returncode == 0, again.stderr[-1500:]
    finally:
        sim.stop()


def test_neither_key_nor_remove_is_exit_2():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "setup-signing", "--connect", "udpout:127.0.0.1:9"],
                          capture_output=True, text=True, cwd=ROOT, timeout=30)
    assert proc.returncode == 2 and "give --signing-key FILE" in proc.stderr
