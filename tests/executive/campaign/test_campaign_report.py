"""The campaign's HTML report (issue 31: with no violation it said "1. none"; no flight's outcome was shown)."""

from executive.campaign.report import _html, summarise

ABOUT = {"mission": "m.yaml", "seed": 7, "faults": "random", "autopilot": "ardupilot"}


def _record(n, summary=None, classes=(), violations=(), error=None):
    r = {"flight": {"number": n, "seed": 100 + n, "classes": list(classes), "faults": []}, "summary": summary,
         "violations": list(violations), "command": f"bt-exec run m.yaml --sim-seed {100 + n}", "folder": f"f/{n}"}
    if error:
        r["error"] = error
    return r


def test_every_flight_has_a_row_with_its_outcome_and_reason():
    report = summarise([_record(2, {"result": "aborted", "reason": "upload failed: denied"}, ["nack"]),
                        _record(1, {"result": "completed", "reason": "mission completed"}),
                        _record(3, error="the autopilot did not start")], ABOUT)
    assert [f["flight"] for f in report["by_flight"]] == [1, 2, 3]
    page = _html(report)
    flights = page[page.index("<h2>Flights</h2>"):]
    assert "<td>2</td><td>102</td><td>nack</td><td>aborted</td><td>upload failed: denied</td><td>-</td>" in flights
    assert "<td>1</td><td>101</td><td>no fault</td><td>completed</td><td>mission completed</td>" in flights
    assert "<td>not flown</td><td>the autopilot did not start</td>" in flights
    assert "No flight broke a rule." in page and "<li>none</li>" not in page


def test_a_flight_that_broke_a_rule_names_it_in_its_row_and_in_the_violations():
    broke = {"rule": "one_arm_one_start", "detail": "armed twice"}
    page = _html(summarise([_record(1, {"result": "completed", "reason": "mission completed"},
                                    violations=[broke])], ABOUT))
    assert "<ol><li><b>one_arm_one_start</b>, flight 1 (seed 101; no fault): armed twice" in page
    assert "<td>mission completed</td><td>one_arm_one_start</td>" in page
