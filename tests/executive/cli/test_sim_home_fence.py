"""A take-off point on the wrong side of the mission's fence under ``run --sim`` (issue 31, item 7): the
simulator's home inside an exclusion zone, or outside an inclusion zone, is bad input, said by the zone's own
file:line before the simulator starts: exit 2, no traceback."""

from __future__ import annotations

import pytest

from executive.cli.main import main
from tests.conftest import ROOT

TREE = ROOT / "trees" / "survey.yaml"


def _mission(tmp_path, zone: str) -> str:
    path = tmp_path / "m.yaml"
    path.write_text(f"name: fenced\ntree: {TREE}\npois:\n  - [-30.0724, -51.1194]\nfence:\n  zones:\n"
                    f"    - {zone}\nparameters: {{altitude_m: 25, max_distance_m: 500}}\n")
    return str(path)


@pytest.mark.parametrize(("zone", "home", "said"), [
    ("exclusion: {center: [-30.0720, -51.1200], radius_m: 50}", None,
     "the take-off point is inside the exclusion circle of 50 m at {m}:7:18 (-30.0720000, -51.1200000): "
     "the simulator's home"),
    ("exclusion: {center: [-30.0700, -51.1200], radius_m: 50}", "-30.07,-51.12,10",
     "the take-off point is inside the exclusion circle of 50 m at {m}:7:18 (-30.0700000, -51.1200000): "
     "--sim-home -30.07,-51.12,10"),
    ("inclusion: [[-30.0722, -51.1198], [-30.0722, -51.1190], [-30.0728, -51.1190], [-30.0728, -51.1198]]", None,
     "the take-off point is outside the inclusion polygon of 4 vertices at {m}:7:18 (-30.0720000, -51.1200000)"),
])
def test_a_simulator_home_outside_the_fence_is_exit_2_by_the_zones_line(tmp_path, capsys, zone, home, said):
    mission = _mission(tmp_path, zone)
    argv = ["run", mission, "--sim", "--speedup", "20"] + ([f"--sim-home={home}"] if home else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert said.format(m=mission) in err, err
    assert "Traceback" not in err and "fence_margin_m" not in err
