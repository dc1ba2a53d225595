"""Issue 33's 14.3 m case, on the stepped clock: seed 7's mission 3 of three vehicles. bravo's API falls silent for
56 s (api_silent at 39.6 s) while its executive flies its survey band on; the coordinator gives the band to alpha.
The survey is flown at its own altitude_m, not on the vehicles' layers (each flies to its band on its own layer), so
the two would fly one band at one altitude. Now alpha is held beside where bravo is predicted, and once bravo answers
again its band is its own: alpha skips it. No rule is broken, and the two stay apart."""

from __future__ import annotations

import json

import pytest

from executive.campaign.fleet_invariants import check_fleet
from executive.campaign.fleet_logs import read_run_folder
from executive.campaign.fleet_world import BaseFleet, draw_world
from executive.campaign.stepped_fleet import fly_fleet
from tests.conftest import ROOT

pytest.importorskip("ortools")


@pytest.mark.slow
@pytest.mark.timeout(300)
def test_a_silent_vehicle_flying_its_band_on_is_not_met_by_the_one_given_it(tmp_path):
    world = draw_world(7, 3, BaseFleet.read(ROOT / "missions" / "fleet.yaml"), vehicles=3)
    assert [(f.kind, f.vehicle) for f in world.fleet_faults] == [("api_silent", "bravo")]  # the world drawn
    world.write(tmp_path)
    summary = fly_fleet(world, tmp_path)
    check = check_fleet(read_run_folder(tmp_path, world))
    assert check.violations == [], [v.detail for v in check.violations]
    # Apart on one level: closer than 15 m only a layer apart (alpha at 40 m under bravo on its 45 m layer, on its
    # way to its band, came within 14.5 m horizontally).
    assert summary["separation"]["closest_on_one_level"]["horizontal_m"] >= 15.0, summary["separation"]
    events = [json.loads(line) for line in (tmp_path / "coordinator.jsonl").read_text().splitlines()]
    dropout = next(e for e in events if e["kind"] == "dropout")
    assert dropout["vehicle"] == "bravo" and "has not answered" in dropout["message"]
    back = next(e for e in events if e["kind"] == "heard_again")
    assert back["vehicle"] == "bravo" and sorted(back["skipped"]["alpha"]) == sorted(dropout["left"])
    assert summary["pois_flown"] == summary["pois_total"]
