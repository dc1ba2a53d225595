"""Bad input never flies (issue 13): a corpus of broken missions, trees and PoI files, each flown with
``bt-exec run … --connect`` at a simulator that is up and listening. Each must be exit 2 with a ``file:line``
message naming the broken file, and the simulator's trace must show that not one byte arrived from the
executive."""

import struct
import time

import pytest

from executive.cli.main import main
from tests.conftest import ROOT, read_trace, sim_url

TREE = str(ROOT / "trees" / "survey.yaml")


def mission(pois: str, tree: str = TREE) -> str:
    return (f"name: broken\ntree: {tree}\npois: {pois}\n"
            "parameters: {altitude_m: 20}\n")


CASES = {
    # name: (files to write {name: text or bytes}, the file flown, the message's start, its text)
    "YAML syntax": ({"m.yaml": "name: x\ntree: [a\n"}, "m.yaml", "m.yaml:3:1", "YAML syntax error"),
    "a top-level key misspelt": ({"m.yaml": mission("[[-30.07, -51.12]]") + "paramters: {}\n"}, "m.yaml",
                                 "m.yaml:5:1", "paramters"),
    "an unknown leaf": ({"t.yaml": "root:\n  sequence:\n    memory: true\n    children:\n      - FlyToTheMoon: {}\n",
                         "m.yaml": mission("[[-30.07, -51.12]]", "t.yaml")}, "m.yaml", "t.yaml:5:9",
                        "FlyToTheMoon"),
    "an include cycle": ({"a.yaml": "root:\n  subtree: b.yaml\n",
                          "b.yaml": "root:\n  sequence: {memory: false, children: [{subtree: a.yaml}]}\n",
                          "m.yaml": mission("[[-30.07, -51.12]]", "a.yaml")}, "m.yaml", "b.yaml:2",
                         "include cycle"),
    "a truncated path.poi": ({"p.poi": struct.pack("<4d", -30.07, -51.12, -30.071, -51.121)[:27],
                              "m.yaml": mission("{file: p.poi}")}, "m.yaml", "p.poi", "not a whole number"),
    "a NaN coordinate": ({"p.csv": "lat,lon\n-30.07,-51.12\nnan,-51.121\n", "m.yaml": mission("{file: p.csv}")},
                         "m.yaml", "p.csv:3", "not a finite number"),
    "a latitude beyond 90": ({"p.csv": "lat,lon\n-30.07,-51.12\n95.0,-51.121\n",
                              "m.yaml": mission("{file: p.csv}")}, "m.yaml", "p.csv:3", "outside -90..90"),
    "an empty PoI list": ({"m.yaml": mission("[]")}, "m.yaml", "m.yaml:3", "the PoI list is empty"),
    "an empty PoI file": ({"p.csv": "lat,lon\n", "m.yaml": mission("{file: p.csv}")}, "m.yaml", "p.csv",
                          "no PoIs"),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_broken_input_is_exit_2_and_nothing_reaches_the_autopilot(case, tmp_path, make_sim, capsys):
    files, flown, where, said = CASES[case]
    for name, body in files.items():
        path = tmp_path / name
        if isinstance(body, bytes):
            path.write_bytes(body)
        else:
            path.write_text(body)
    sim = make_sim()
    time.sleep(0.3)  # the simulator is up and streaming its heartbeat, to nobody yet
    code = main(["run", str(tmp_path / flown), "--connect", sim_url(sim)])
    err = capsys.readouterr().err
    time.sleep(0.3)  # anything sent would have arrived
    sim.stop()
    assert code == 2, err
    assert f"{tmp_path / where.split(':')[0]}" in err and where in err.replace(str(tmp_path) + "/", ""), err
    assert said in err, err
    assert [r for r in read_trace(sim.trace_path) if r.get("dir") == "in"] == []
