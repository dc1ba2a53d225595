"""The pieces of the coordinator that need no flight: the gated tree, drop-out reasons, PoI numbers."""

from __future__ import annotations

from pathlib import Path

import yaml

from executive.cli.inputs import leaves
from executive.fleet.dropouts import dropout_reason
from executive.fleet.executives import START_INPUT, Executive, gated_tree
from executive.fleet.vehicles import VehicleTrack
from executive.flight.mission_file import load_mission

ROOT = Path(__file__).resolve().parents[3]


def test_the_gated_tree_holds_the_mission_behind_the_start_input(tmp_path: Path) -> None:
    tree = gated_tree(ROOT / "trees" / "survey.yaml", tmp_path / "alpha.tree.yaml")
    doc = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    doc.update(tree=str(tree), pois={"file": str(ROOT / "missions" / "path.poi"), "format": "float64"})
    (tmp_path / "m.yaml").write_text(yaml.safe_dump(doc))
    mission = load_mission(tmp_path / "m.yaml", leaves())
    assert START_INPUT in mission.tree.inputs
    kinds = [kind for kind, _ in mission.leaves()]
    assert kinds[0] == "WaitForStart" and "Arm" in kinds
    assert kinds.index("WaitForStart") < kinds.index("UploadMission")
    # the mission's values still reach the base tree through the subtree's parameters
    plan = next(params for kind, params in mission.leaves() if kind == "PlanRoute")
    assert plan["altitude_m"] == 40 and plan["max_distance_m"] == 800


def test_what_counts_as_a_drop_out() -> None:
    v = VehicleTrack("alpha", 0, None, last_ok=100.0)
    assert dropout_reason(v, True, 105.0, 10.0) is None
    assert dropout_reason(v, True, 111.0, 10.0) == \
        "its onboard API has not answered for 11 s (lost_after_s 10)"
    assert dropout_reason(v, False, 101.0, 10.0) == "its run ended"
    v.state = {"emergency": {"in_charge": "battery_low", "fired": ["battery_low"]}}
    assert dropout_reason(v, True, 101.0, 10.0) == "emergency battery_low in charge"


def test_its_own_numbers_are_the_fleet_pois() -> None:
    v = VehicleTrack("bravo", 1, None, numbers=[7, 2, 5], assigned=[7, 2, 5])
    v.numbers += [9]  # PoI 4 of its run: one added in flight
    v.assigned += [9]
    state = {"progress": {"reached": [1, 4]}}
    assert v.reached_now(state) == {7, 9}
    v.reached |= v.reached_now(state)
    assert v.left() == [2, 5]


def test_an_executive_summary_is_its_last_json_line(tmp_path: Path) -> None:
    out = tmp_path / "a.out.json"
    out.write_text('noise\n{"result": "completed", "exit_code": 0}\n')
    assert Executive("a", "http://127.0.0.1:1", None, out=str(out)).summary() == \
        {"result": "completed", "exit_code": 0}
    assert Executive("a", "http://127.0.0.1:1", None, out=str(tmp_path / "none")).summary() is None


def test_an_executives_api_port_is_drawn_below_the_ephemeral_range_and_is_free():
    """Two fleets started at once (two Ray nodes on one machine) were given one port by the kernel's bind to 0:
    one coordinator then polled the other fleet's vehicle. Ports are drawn at random below 32768."""
    import socket

    from executive.fleet.executives import API_PORTS, free_port
    drawn = [free_port() for _ in range(20)]
    assert all(p in API_PORTS and p < 32768 for p in drawn)
    assert len(set(drawn)) > 15  # at random, not the kernel's next
    with socket.socket() as held:
        held.bind(("127.0.0.1", drawn[0]))
        held.listen()
        again = [free_port() for _ in range(50)]
    assert drawn[0] not in again


def test_a_vehicles_mission_names_its_gated_tree_beside_it_whatever_the_folder_is_called(tmp_path: Path,
                                                                                          monkeypatch) -> None:
    """`bt-exec fleet --out run` and a campaign's replay (`-o again-53`) give a folder relative to the working
    directory; the mission file's tree is read relative to the mission file, so the mission names it by its name
    only. Before, it named `run/alpha.tree.yaml`, looked for in `run/run/`, and no vehicle flew."""
    import sys
    import time

    from executive.fleet.executives import start_executive
    monkeypatch.chdir(tmp_path)
    Path("run").mkdir()
    doc = yaml.safe_load((ROOT / "missions" / "survey.yaml").read_text())
    doc["pois"] = {"file": str(ROOT / "missions" / "path.poi"), "format": "float64"}
    check = ("import sys; from executive.cli.inputs import leaves; from executive.flight.mission_file import "
             "load_mission; print(load_mission(sys.argv[2], leaves()).tree.path)")
    ex = start_executive("alpha", doc, ROOT / "trees" / "survey.yaml", Path("run"), None,
                         bt_exec=[sys.executable, "-c", check])
    assert yaml.safe_load(Path("run/alpha.mission.yaml").read_text())["tree"] == "alpha.tree.yaml"
    for _ in range(300):
        if not ex.alive():
            break
        time.sleep(0.1)
    assert Path(ex.err or "").read_text() == ""
    assert Path(ex.out or "").read_text().strip().endswith("run/alpha.tree.yaml")
