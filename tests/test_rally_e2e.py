"""A fenced mission with a rally point, flown on the simulator as each autopilot: its closing RTL lands at the
rally point on ArduCopter and on PX4 alike (tests/sitl/test_flights.py flies the same on both SITLs)."""

from __future__ import annotations

import pytest

from executive.mission.geodesy import distance_m
from tests.conftest import ROOT
from tests.test_survey_e2e import events, fly

pytestmark = [pytest.mark.timeout(120), pytest.mark.slow]

RALLY_POINT = (-30.0742, -51.1175)
FENCED = """name: fenced with a rally point
tree: {tree}
pois: [[-30.0722, -51.1185], [-30.0740, -51.1175]]
fence:
  zones:
    - inclusion: [[-30.0670, -51.1260], [-30.0770, -51.1260], [-30.0770, -51.1130], [-30.0670, -51.1130]]
rally:
  - [{lat}, {lon}, 20]
parameters: {{altitude_m: 25, end: rtl, max_distance_m: 800, max_altitude_m: 120}}
"""


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_the_closing_rtl_lands_at_the_rally_point(make_sim, tmp_path, autopilot):
    mission = tmp_path / "fenced.yaml"
    mission.write_text(FENCED.format(tree=ROOT / "trees" / "survey.yaml", lat=RALLY_POINT[0], lon=RALLY_POINT[1]))
    kw = dict(gps_delay_s=2, prearm_s=4, boot_s=1, cruise_mps=5) if autopilot == "px4" else {}
    code, summary, trace, err = fly(make_sim, tmp_path, mission=str(mission), autopilot=autopilot, **kw)
    assert code == 0 and summary["result"] == "completed", err[-3000:]
    assert summary["fence"]["uploaded"]["rally points"] == "1 uploaded and verified"
    assert summary["landed_at"] == "rally point 1"
    landed = events(trace, "landed")
    assert len(landed) == 1 and distance_m(*RALLY_POINT, landed[0]["lat"], landed[0]["lon"]) < 2
    rally = [r["fields"] for r in trace if r.get("dir") == "in" and r["type"] == "MISSION_ITEM_INT"
             and r["fields"]["mission_type"] == 2]
    assert [f["frame"] for f in rally] == [3]  # GLOBAL_RELATIVE_ALT: the frame PX4's RTL takes
