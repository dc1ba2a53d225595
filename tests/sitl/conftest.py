"""Real autopilots for the tests marked ``sitl``: ArduCopter SITL and PX4 SITL (SIH).

Each test starts its own ArduCopter from ``../shared/ardupilot-sitl/`` (or the
folder ``$BTEXEC_SITL`` names, holding ``arducopter`` and ``copter.parm``) in a
temporary folder, on free TCP ports, at speed-up 10 with ``-w`` (a fresh
vehicle), and stops it by its process id. The PX4 tests start PX4 from
``../shared/px4-sitl/`` (or ``$BTEXEC_PX4``) with its launcher, in a temporary
folder (a fresh vehicle), with an instance number no other PX4 on the machine
holds, at speed-up 10. Without a package its tests are skipped with one line
saying where it looked.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from executive.mavlink.mavutil_v2 import mavutil
from executive.sitl.arducopter import ArduCopterSitl
from executive.sitl.faults import AutopilotTime, FaultRelay, UdpFaultRelay
from executive.sitl.ground_station import GroundStation
from executive.sitl.px4 import Px4Sitl
from tests.conftest import ROOT

M = mavutil.mavlink
SITL_DIR = Path(os.environ.get("BTEXEC_SITL") or ROOT.parent / "shared" / "ardupilot-sitl")
ARDUCOPTER = SITL_DIR / "arducopter"
SPEEDUP = 10
HOME = (-30.0722, -51.1200, 10.0)

pytestmark = pytest.mark.sitl


PX4_DIR = Path(os.environ.get("BTEXEC_PX4") or ROOT.parent / "shared" / "px4-sitl")
PX4_LAUNCHER = PX4_DIR / "run-px4-sih.sh"
NO_ARDUCOPTER = (f"ArduCopter SITL not found at {ARDUCOPTER} (set BTEXEC_SITL to a folder with arducopter and "
                 "copter.parm)")
NO_PX4 = f"PX4 SITL not found at {PX4_LAUNCHER} (set BTEXEC_PX4 to a folder with run-px4-sih.sh and bin/px4)"


def pytest_collection_modifyitems(config, items):
    here = Path(__file__).parent
    for item in items:
        if Path(item.fspath).is_relative_to(here):
            item.add_marker(pytest.mark.sitl)
            wants = set(item.fixturenames)
            which = getattr(item, "callspec", None) and item.callspec.params.get("autopilot")
            needs_px4 = "px4" in wants or which == "px4"
            needs_arducopter = "arducopter" in wants or which == "arducopter"
            if needs_arducopter and not os.access(ARDUCOPTER, os.X_OK):
                item.add_marker(pytest.mark.skip(reason=NO_ARDUCOPTER))
            if needs_px4 and not os.access(PX4_LAUNCHER, os.X_OK):
                item.add_marker(pytest.mark.skip(reason=NO_PX4))


class Sitl(ArduCopterSitl):
    """ArduCopter SITL from SITL_DIR, on a free base port, in ``workdir`` (the campaign's launcher)."""

    def __init__(self, workdir: Path, home=HOME, speedup=SPEEDUP, params: dict | None = None):
        super().__init__(workdir, home, speedup, params, SITL_DIR)

    def relay(self):
        """A tapped relay on SERIAL0 (executive.sitl.faults.FaultRelay, no faults): ``messages()`` is what the
        executive sent, ``stall(s)`` drops both ways."""
        return FaultRelay(self.base, AutopilotTime(self.speedup), [], 0, tap=True)


@pytest.fixture
def arducopter(tmp_path):
    yield from _running(Sitl(tmp_path))


class Px4(Px4Sitl):
    """PX4 SITL with its SIH quadrotor from PX4_DIR, in ``workdir`` (executive.sitl.px4)."""

    def __init__(self, workdir: Path, home=HOME, speedup=SPEEDUP, params: dict | None = None, **kw):
        super().__init__(workdir, home, speedup, params, PX4_DIR, **kw)

    def relay(self):
        """A tapped relay on the API link (executive.sitl.faults.UdpFaultRelay, no faults), as Sitl.relay."""
        return UdpFaultRelay(self.api_in_port, AutopilotTime(self.speedup), [], 0, tap=True)


def _running(sitl):
    try:
        yield sitl
    finally:
        sitl.stop()


@pytest.fixture
def px4(tmp_path):
    yield from _running(Px4(tmp_path))


@pytest.fixture(params=["arducopter", "px4"])
def autopilot(request, tmp_path):
    """The same scenario on each real autopilot: ArduCopter SITL, then PX4 SITL."""
    yield from _running(Sitl(tmp_path) if request.param == "arducopter" else Px4(tmp_path))


@pytest.fixture
def ground_station():
    made = []

    def make(sitl: Sitl) -> GroundStation:
        g = GroundStation(sitl.gcs_url)
        made.append(g)
        return g

    yield make
    for g in made:
        g.close()


def bt_exec(*args, timeout=240, cwd=ROOT):
    """Run a bt-exec process; (exit code, the --json summary or None, stderr)."""
    proc = subprocess.run([sys.executable, "-m", "executive.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd)
    summary = None
    for line in reversed(proc.stdout.strip().splitlines()):
        try:
            summary = json.loads(line)
            break
        except ValueError:
            continue
    return proc.returncode, summary, proc.stderr


def start_bt_exec(*args, cwd=ROOT):
    return subprocess.Popen([sys.executable, "-m", "executive.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd)


def summary_of(proc, timeout=240):
    out, err = proc.communicate(timeout=timeout)
    summary = None
    for line in reversed(out.strip().splitlines()):
        try:
            summary = json.loads(line)
            break
        except ValueError:
            continue
    return proc.returncode, summary, err


def short_survey(folder: Path, n: int = 3) -> Path:
    """missions/survey.yaml with only its first ``n`` PoIs (inline): for the tests that need the survey's take-off,
    upload and flight and its end, not all ten PoIs (a whole survey is ~35 s of wall time on ArduCopter at 10x)."""
    import struct

    import yaml
    doc = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    raw = (ROOT / "missions" / "path.poi").read_bytes()
    doc["pois"] = [list(struct.unpack_from("<dd", raw, 16 * i)) for i in range(n)]
    doc["tree"] = str(ROOT / "trees" / "survey.yaml")
    path = folder / f"survey-{n}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path
