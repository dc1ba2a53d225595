"""``bt-exec campaign FLEET.yaml --autopilot ardupilot-sitl``: its worlds are ArduCopters with SITL's pack, its
replay says so, and what it cannot fly is refused before anything starts (the flights themselves:
tests/sitl/test_fleet_target.py)."""

from __future__ import annotations

from pathlib import Path

from executive.campaign.fleet_campaign import FleetCampaign, draw_spec
from executive.campaign.fleet_world import BaseFleet
from executive.campaign.sitl_fleet import ARDUCOPTER_ENDURANCE_MIN
from executive.campaign.sitl_fleet_faults import split_faults
from executive.cli.main import main
from tests.conftest import ROOT

FLEET = ROOT / "missions" / "fleet.yaml"


def test_a_sitl_campaign_draws_arducopters_with_sitls_pack_and_replays_on_sitl():
    base = BaseFleet.read(FLEET)
    sitl, sim = FleetCampaign(base, 3, "all", "sitl", vehicles=3), FleetCampaign(base, 3, "all", "process",
                                                                                vehicles=3)
    kinds = set()
    for n in range(1, 9):
        a, b = draw_spec(sitl, n).world, draw_spec(sim, n).world
        kinds |= set(b.personalities.values())
        assert set(a.personalities.values()) == {"ardupilot"}
        assert [v["parameters"]["endurance_min"] for v in a.fleet_document["vehicles"]] == \
            [ARDUCOPTER_ENDURANCE_MIN] * 3
        # the rest of the world as the simulator's campaign draws it
        assert a.fleet_document["work"] == b.fleet_document["work"] and a.fleet_faults == b.fleet_faults
    assert kinds == {"ardupilot", "px4"}
    assert "--autopilot ardupilot-sitl" in sitl.replay(4) and "--fleet-target" not in sitl.replay(4)


def test_what_sitl_cannot_take_is_skipped_with_the_reason():
    taken, skipped = split_faults("ardupilot", ["battery:20@60", "push:300/90@70", "outage:5@80", "nack:no_space"],
                                  "alpha")
    assert [f.kind for f in taken] == ["battery", "outage"]
    assert [(s.fault, s.why) for s in skipped] == [
        ("push:300/90@70", "nothing outside SITL moves the vehicle"),
        ("nack:no_space", "ArduCopter SITL in a fleet cannot be made to do nack")]
    taken, skipped = split_faults("px4", ["battery:20@60", "outage:5@80", "loss:0.1", "garbage:0.05",
                                          "reboot:2@30"], "charlie")
    assert [f.kind for f in taken] == ["battery", "outage", "loss", "garbage"]  # the link's: a UDP relay
    assert [s.fault for s in skipped] == ["reboot:2@30"]


def test_a_sitl_fleet_campaign_is_refused_without_its_sitl_or_with_another_target(tmp_path, capsys):
    out = tmp_path / "c"
    assert main(["campaign", str(FLEET), "--autopilot", "ardupilot-sitl", "--sitl", str(tmp_path / "none"),
                 "-o", str(out)]) == 2
    assert "ArduCopter SITL not found at" in capsys.readouterr().err
    assert main(["campaign", str(FLEET), "--autopilot", "ardupilot-sitl", "--fleet-target", "process",
                 "-o", str(out)]) == 2
    assert "--autopilot ardupilot-sitl flies on SITL: not --fleet-target process" in capsys.readouterr().err
    assert not Path(out).exists()
