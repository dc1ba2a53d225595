"""Seed 7's mission 17 of three vehicles: the allocation gives alpha no work, so no executive is started for it;
the fleet fault drawn for it (its executive killed at 34.7 s) finds nothing to kill, as the process target finds
no pid. Before, the stepped target raised, and the mission's rules then found every PoI flown by nobody."""

from __future__ import annotations

import pytest

from executive.campaign.fleet_invariants import check_fleet
from executive.campaign.fleet_logs import read_run_folder
from executive.campaign.fleet_world import BaseFleet, draw_world
from executive.campaign.stepped_fleet import fly_fleet
from tests.conftest import ROOT

pytest.importorskip("ortools")


@pytest.mark.slow
@pytest.mark.timeout(120)
def test_a_fleet_fault_of_a_vehicle_given_no_work_is_nothing(tmp_path):
    world = draw_world(7, 17, BaseFleet.read(ROOT / "missions" / "fleet.yaml"), vehicles=3)
    assert ("executive_killed", "alpha") in [(f.kind, f.vehicle) for f in world.fleet_faults]  # the world drawn
    world.write(tmp_path)
    summary = fly_fleet(world, tmp_path)
    assert "alpha" not in {v["name"] for v in summary["vehicles"]} or not (tmp_path / "alpha.tlog").exists()
    assert not (tmp_path / "target-error.txt").exists()
    check = check_fleet(read_run_folder(tmp_path, world))
    assert check.violations == [], [v.detail for v in check.violations]
