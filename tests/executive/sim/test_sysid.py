"""The simulator's system id (``bt-exec sim --sysid N``, ``bt-exec run --sim-sysid N``): a fleet's vehicle k is
system k. It speaks as that system, answers only what is addressed to it (or to everyone, target 0), and an
executive flies whatever system id its vehicle has; two vehicles on one link are told apart by it."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from executive.mavlink.link import MavlinkLink
from executive.mavlink.link_config import LinkConfig
from executive.mavlink.mavutil_v2 import mavutil
from executive.sim.autopilot import SimAutopilot
from executive.sim.cli import build, parser
from executive.vehicle.mavlink_vehicle import Vehicle
from tests.conftest import ROOT

M = mavlink2
pytestmark = pytest.mark.slow


def simulator(*args: str) -> SimAutopilot:
    return build(parser().parse_args(["--listen", "udpin:127.0.0.1:0", "--gps-delay", "0", "--prearm", "0",
                                      *args])).start()


def _wait(cond, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return False


def test_the_simulator_speaks_as_its_system_id_and_answers_only_what_is_addressed_to_it():
    sim = simulator("--sysid", "3")
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{sim.transport.address[1]}", source_system=255,
                                     source_component=190, dialect="ardupilotmega")
    try:
        gcs.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=5)
        assert hb is not None and (hb.get_srcSystem(), hb.get_srcComponent()) == (3, 1)

        def ack_for(target: int) -> object:
            gcs.mav.command_long_send(target, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                                      0, 0, 0, 0, 0, 0)
            return gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.5)

        assert ack_for(1) is None  # system 1's: not this one
        ack = ack_for(3)
        assert ack is not None and ack.get_srcSystem() == 3 and ack.target_system == 255
    finally:
        gcs.close()
        sim.stop()


class Hub:
    """One UDP link with two autopilots on it: what the executive sends goes to both, what either sends comes to
    the executive (as a radio shared by two aircraft, or a MAVLink router, would do)."""

    def __init__(self, *sims: SimAutopilot) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.sims = [("127.0.0.1", s.transport.address[1]) for s in sims]
        self.executive: tuple[str, int] | None = None
        self.running = True
        self.thread = threading.Thread(target=self._relay, daemon=True)
        self.thread.start()

    def _relay(self) -> None:
        while self.running:
            try:
                data, peer = self.sock.recvfrom(65535)
            except (TimeoutError, OSError):
                continue
            if peer in self.sims:
                if self.executive is not None:
                    self.sock.sendto(data, self.executive)
            else:
                self.executive = peer
                for s in self.sims:
                    self.sock.sendto(data, s)

    def close(self) -> None:
        self.running = False
        self.thread.join(2)
        self.sock.close()


@pytest.mark.parametrize("wanted, other", [(3, 2), (2, 3)])
def test_two_vehicles_on_one_link_the_executive_flies_the_one_it_was_given(wanted, other):
    sims = {n: simulator("--sysid", str(n)) for n in (2, 3)}
    hub = Hub(sims[2], sims[3])
    link = MavlinkLink(LinkConfig(url=f"udpout:127.0.0.1:{hub.port}", target_system=wanted))
    try:
        link.open()
        assert link.wait_autopilot(10)
        assert link.target_system == wanted
        assert _wait(lambda: link.store.snapshot().lat_deg is not None)
        req = Vehicle(link).set_mode("GUIDED")
        assert _wait(lambda: req.finished) and req.result.name == "ACCEPTED"
        assert sims[wanted].model.mode == "GUIDED"
        assert sims[other].model.mode == "STABILIZE"  # addressed to the other system: not taken
    finally:
        link.close()
        hub.close()
        for s in sims.values():
            s.stop()


def test_the_survey_flies_end_to_end_on_a_simulator_of_system_id_3(tmp_path):
    trace = tmp_path / "sim.jsonl"
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                           "--sim", "--sim-clock", "stepped", "--sim-seed", "1", "--sim-sysid", "3",
                           "--sim-trace", str(trace), "--sim-args", "--gps-delay=20 --prearm=5", "--json",
                           "--log", str(tmp_path / "run.jsonl")],
                          capture_output=True, text=True, timeout=110, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert summary["result"] == "completed" and summary["pois_reached"] == summary["pois_total"] == 10
    assert "autopilot found: sysid 3" in proc.stderr
    with open(trace) as lines:
        sent = [json.loads(line) for line in lines]
    addressed = [r["fields"]["target_system"] for r in sent
                 if r.get("dir") == "in" and "target_system" in r.get("fields", {})]
    assert addressed and set(addressed) == {3}


def test_a_sysid_out_of_range_is_exit_2_naming_the_option():
    proc = subprocess.run([sys.executable, "-m", "executive.cli", "run", str(ROOT / "missions" / "survey.yaml"),
                           "--sim", "--sim-sysid", "0"], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and "--sim-sysid" in proc.stderr and "1 to 255" in proc.stderr
