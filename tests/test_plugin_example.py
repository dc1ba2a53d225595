"""The example plugin package (examples/payload, pip-installed by README's test command): its leaves are found
through their entry point, its tree renders, and it flies on the simulator, its drop set through the API."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.conftest import ROOT, read_trace, sim_url
from tests.flights import ApiFlight, running
from tests.test_survey_e2e import events

pytest.importorskip("bt_exec_payload", reason="the example plugin is not installed (pip install -e examples/payload)")
EXAMPLE = ROOT / "examples" / "payload"


def test_its_leaves_come_from_its_entry_point_and_its_tree_renders(tmp_path):
    out = subprocess.run([sys.executable, "-m", "executive.cli", "leaves", "--json"], capture_output=True,
                         text=True, timeout=60, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    by_name = {x["name"]: x for x in json.loads(out.stdout)}
    assert by_name["PayloadRelease"]["origin"].startswith("package bt-exec-payload 0.1.0 (entry point payload")
    assert by_name["PayloadRelease"]["acts"] and by_name["WaitForInput"]["reads"][1]["type"] == "bool"
    svg = tmp_path / "delivery.svg"
    done = subprocess.run([sys.executable, "-m", "executive.cli", "render", str(EXAMPLE / "missions" / "delivery.yaml"),
                           "-o", str(svg)], capture_output=True, text=True, timeout=60, cwd=ROOT)
    if done.returncode == 2 and "dot" in done.stderr:
        pytest.skip("graphviz's dot is not installed")
    assert done.returncode == 0, done.stderr
    assert "PayloadRelease" in svg.read_text() and "WaitForInput" in svg.read_text()


@pytest.mark.slow
@pytest.mark.timeout(150)
def test_the_delivery_flies_and_drops_once_the_input_says_the_zone_is_clear(make_sim, tmp_path):
    sim = make_sim(speedup=10)
    flight = ApiFlight(EXAMPLE / "missions" / "delivery.yaml", sim_url(sim), tmp_path)
    state = flight.wait_for("waiting for the drop", lambda s: running(s, "WaitForInput") and
                            (s["progress"]["pois_reached"] or 0) >= 1)
    assert state["inputs"]["drop_zone_clear"]["value"] is False
    from executive.api.client import ApiError
    with pytest.raises(ApiError) as wrong:  # not a bool: bad input, answered before the tree sees it
        flight.api.set_input("drop_zone_clear", "yes")
    assert wrong.value.status == 400 and "drop_zone_clear must be true or false, not 'yes'" in str(wrong.value)
    answer = flight.api.set_input("drop_zone_clear", True)
    assert answer.accepted, answer
    code, summary = flight.summary()
    sim.stop()
    assert code == 0 and summary["result"] == "completed" and summary["pois_reached"] == 3, summary
    trace = read_trace(sim.trace_path)
    drops = events(trace, "servo")
    assert [(d["servo"], d["pwm"]) for d in drops] == [(9, 1900)]
    took_off = events(trace, "mission_start")[0]["wall"]
    landed = events(trace, "landed")[0]["wall"]
    assert took_off < drops[0]["wall"] < landed
