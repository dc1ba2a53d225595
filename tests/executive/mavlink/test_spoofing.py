"""Nobody else on the link steers the executive (issue 13).

The survey is flown against the simulator; once the executive has found its autopilot, a second sender on the
same UDP link floods the executive's port: another system (sysid 7) claiming to be an armed autopilot in RTL
with an empty battery, and asking for mission items, refusing uploads and commands addressed to us; and a
second component of the autopilot's own system (sysid 1, compid 99, a camera say) refusing them too. None of
it may count: no emergency, the upload read back equal, every PoI flown, home and disarmed. (Two autopilots
heard *before* the executive has chosen one are another matter: it takes the first, or
``connection.target_system``.)
"""

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT

PROBE = r"""
import json, socket, sys, threading, time
from pymavlink.dialects.v20 import ardupilotmega as M
from executive.mavlink import link

sent = {"n": 0}
stop = threading.Event()


def spoof(lk):
    lk.discovered.wait(30)  # the executive has found its autopilot; then the flood begins
    port = lk._conn.port.getsockname()[1]
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)

    class Out:
        def write(self, buf):
            s.sendto(buf, ("127.0.0.1", port))

    other, camera = M.MAVLink(Out(), srcSystem=7, srcComponent=1), M.MAVLink(Out(), srcSystem=1, srcComponent=99)
    for m in (other, camera):
        m.WIRE_PROTOCOL_VERSION = "2.0"
    seq = 0
    while not stop.is_set():
        other.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                             M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | M.MAV_MODE_FLAG_SAFETY_ARMED, 6,
                             M.MAV_STATE_CRITICAL)
        other.sys_status_send(0, 0, 0, 0, 9000, 3000, 0, 0, 0, 0, 0, 0, 0)
        other.battery_status_send(0, 0, 1, 32767, [3000] * 10, 3000, 5000, -1, 0)
        for m in (other, camera):
            m.mission_request_int_send(1, 191, seq % 7, 0)
            m.mission_request_send(1, 191, seq % 5, 0)
            m.mission_ack_send(1, 191, M.MAV_MISSION_DENIED, 0)
            m.command_ack_send(M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_RESULT_DENIED, 0, 0, 1, 191)
            m.command_ack_send(M.MAV_CMD_DO_SET_MODE, M.MAV_RESULT_DENIED, 0, 0, 1, 191)
            m.command_ack_send(M.MAV_CMD_MISSION_START, M.MAV_RESULT_FAILED, 0, 0, 1, 191)
        camera.heartbeat_send(M.MAV_TYPE_CAMERA, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE)
        sent["n"] += 16
        seq += 1
        time.sleep(0.02)


original_open = link.MavlinkLink.open


def open_and_spoof(self, reader=True, port=None):
    original_open(self, reader, port)
    threading.Thread(target=spoof, args=(self,), daemon=True).start()


link.MavlinkLink.open = open_and_spoof
import logging
WARNINGS = []
keep = type("Keep", (logging.Handler,), {"emit": lambda h, r: WARNINGS.append(r)})
logging.getLogger("bt_exec.link").addHandler(keep())
from executive.cli.main import main
code = main(["run", sys.argv[1] + "/missions/survey.yaml", "--sim", "--speedup", "50", "--json", "-q"])
stop.set()
print("SPOOFED", sent["n"])
print("WARNED", int(any("another autopilot" in r.getMessage() for r in WARNINGS)))
raise SystemExit(code)
"""


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_another_system_and_another_component_change_nothing():
    proc = subprocess.run([sys.executable, "-c", PROBE, str(ROOT)], capture_output=True, text=True, cwd=ROOT,
                          timeout=110)
    lines = proc.stdout.strip().splitlines()
    spoofed = int(next(line for line in lines if line.startswith("SPOOFED")).split()[1])
    summary = json.loads(next(line for line in lines if line.startswith("{")))
    assert spoofed > 1000  # the flood ran through the flight
    assert proc.returncode == 0, (summary, proc.stderr[-1500:])
    assert summary["result"] == "completed" and summary["emergencies"] == []
    assert summary["pois_reached"] == summary["pois_total"] == 10
    assert summary["upload_s"] is not None
    assert "WARNED 1" in lines  # the operator is told once that another autopilot is on the link
