"""The mission replaced from another ground station, on the simulator (issue 31, item 5): a second station on
the autopilot's other link uploads a mission of its own mid-survey and sets its item 1. The executive sends
nothing after that, stops counting PoIs, watches the landing and ends ``mission_replaced``, exit 4.
tests/sitl/test_mission_replaced.py flies the same on ArduCopter SITL and PX4 SITL."""

import pytest

from executive.tree.outcome import EXIT_MISSION_REPLACED
from tests.test_survey_e2e import events, fly

pytestmark = [pytest.mark.timeout(120), pytest.mark.slow]

ACTING = ("COMMAND_LONG", "COMMAND_INT", "SET_MODE", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_SET_CURRENT",
          "MISSION_CLEAR_ALL")


@pytest.mark.parametrize("autopilot", ["ardupilot", "px4"])
def test_a_second_stations_mission_ends_the_run_mission_replaced_and_nothing_is_sent(make_sim, tmp_path,
                                                                                    autopilot):
    code, summary, trace, err = fly(make_sim, tmp_path, faults=["mission:3@80"], autopilot=autopilot)
    assert code == EXIT_MISSION_REPLACED == 4, (summary, err[-3000:])
    assert summary["result"] == "mission_replaced" and summary["emergency"] == "mission_replaced"
    assert summary["reason"].startswith("mission_replaced: "), summary["reason"]
    upload = events(trace, "second_station_upload")
    assert upload and upload[0]["result"] == 0, upload
    after = [r for r in trace if r.get("dir") == "in" and r["type"] in ACTING and r["wall"] > upload[0]["wall"]]
    assert after == [], after
    assert events(trace, "disarmed")  # watched to the ground: the other station's RTL
    assert "executive stops commanding: the mission was replaced" in err
    # Its PoIs counted up to the replacement, not the other mission's items reached after it.
    assert 0 < summary["pois_reached"] < 10, summary


def test_the_executives_own_change_in_flight_is_not_a_replacement(make_sim, tmp_path):
    """Our own uploads in flight (here a resume of a paused mission by MISSION_SET_CURRENT after a new upload)
    are told apart: tests/test_changes_in_flight.py flies the API's changes; this is the survey with its fence
    and rally uploads, flown to the end with the condition in the tree."""
    code, summary, _trace, err = fly(make_sim, tmp_path)
    assert code == 0 and summary["result"] == "completed", (summary, err[-3000:])
    assert "mission_replaced" not in err
