"""Lossy and broken links, judged against what the simulator holds (bench/links.py runs the figures)."""

import pytest

from bench import links

pytestmark = [pytest.mark.slow, pytest.mark.timeout(600)]


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    mission = links.write_mission(tmp_path_factory.mktemp("links") / "grid.waypoints", 12)
    return mission, links.reference(mission)


@pytest.mark.parametrize("loss", links.LOSS_RATES)
@pytest.mark.parametrize("seed", [1])
def test_an_upload_under_loss_is_right_or_fails_with_a_reason(grid, loss, seed):
    mission, clean = grid
    trial = links.upload_trial(mission, clean, loss, seed)
    assert trial["verdict"] in ("ok", "failed cleanly"), trial
    if trial["verdict"] == "failed cleanly":
        assert trial["code"] == 1 and trial["reason"]


def test_an_upload_through_a_short_outage_succeeds_and_a_long_one_fails_cleanly(grid):
    mission, clean = grid
    short = links.upload_trial(mission, clean, outage=(6, 1.0))
    assert short["verdict"] == "ok", short
    long = links.upload_trial(mission, clean, outage=(6, 4.0))
    assert long["verdict"] == "failed cleanly" and long["reason"] == "timeout", long


def test_a_flight_through_an_8_s_outage_resynchronises_and_completes():
    flight = links.flight_trial("outage:8@50")
    assert flight["verdict"] == "ok", flight
    assert flight["link_outages"] >= 1 and flight["arms"] == 1 and flight["uploads"] == 1
    assert flight["pois"] == "10/10" and flight["landed"] == 1
