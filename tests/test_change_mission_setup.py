"""ChangeMission loads the re-plan's planner (numpy, pyproj) in its setup, before the flight, where an onboard API
serves it, so that the first change in flight does not hold the tick while they load; with replan: off, or with no
API (no change can come), it loads nothing."""

import subprocess
import sys

import pytest

from tests.conftest import ROOT

PROGRAM = """
import sys
from behaviours.change_mission import ChangeMission
leaf = ChangeMission(replan=sys.argv[1])
before = [m for m in ("numpy", "pyproj") if m in sys.modules]
leaf.setup(vehicle=object(), serves_requests=sys.argv[2] == "api")
print(before, [m for m in ("numpy", "pyproj") if m in sys.modules])
"""


@pytest.mark.parametrize(("replan", "api", "loaded"), [("on_new_poi", "api", ["numpy", "pyproj"]),
                                                       ("off", "api", []), ("on_new_poi", "none", [])])
def test_setup_loads_the_planner_before_the_flight_when_it_replans(replan, api, loaded):
    out = subprocess.run([sys.executable, "-c", PROGRAM, replan, api], capture_output=True, text=True, cwd=ROOT,
                         timeout=50)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split("\n")[0] == f"[] {loaded}", out.stdout
