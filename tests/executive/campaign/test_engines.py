"""The campaign's engines map any mission function (a fleet mission's): on the local pool, and on a Ray cluster of
two nodes on this machine, where each job runs in a folder of its node's own and its files come back."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import pytest

from executive.campaign.engines import LocalPool, in_folder, landed


def fleet_mission(number: int, seconds: float, folder: str) -> dict[str, Any]:
    """A stand-in fleet mission: a run folder's files, and where it ran."""
    node = None
    try:
        import ray
        if ray.is_initialized():
            node = ray.get_runtime_context().get_node_id()
    except ImportError:
        pass
    time.sleep(seconds)
    run = Path(folder)
    (run / "coordinator.jsonl").write_text(json.dumps({"kind": "summary", "mission": number}) + "\n")
    (run / "alpha").mkdir(exist_ok=True)
    (run / "alpha" / "flight.jsonl").write_text(f"mission {number}\n")
    summary = {"mission": number, "exit_code": 0, "folder": str(run)}
    (run / "summary.json").write_text(json.dumps(summary))
    return {**summary, "node": node, "pid": os.getpid()}


def test_a_job_away_from_its_folder_brings_its_files_back(tmp_path):
    record = in_folder(fleet_mission, (7, 0.0), None)
    assert set(record["files"]) == {"coordinator.jsonl", "alpha/flight.jsonl", "summary.json"}
    assert record["folder"] == record["node_folder"] and not Path(record["node_folder"]).exists()
    here = landed(record, tmp_path / "m7")
    assert here["folder"] == str(tmp_path / "m7") and "files" not in here and "node_folder" not in here
    assert (tmp_path / "m7" / "alpha" / "flight.jsonl").read_text() == "mission 7\n"
    assert json.loads((tmp_path / "m7" / "summary.json").read_text())["mission"] == 7


def test_the_local_pool_maps_a_mission_function_into_each_folder(tmp_path):
    jobs = [((n, 0.0), tmp_path / f"{n:04d}") for n in range(1, 4)]
    for _, folder in jobs:
        folder.mkdir()
    got = dict(LocalPool(2).map(fleet_mission, jobs))
    assert sorted(got) == [folder for _, folder in jobs]
    for folder, record in got.items():
        assert record["folder"] == str(folder) and (folder / "summary.json").exists()
    assert len({r["pid"] for r in got.values()}) >= 1


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_a_two_node_ray_cluster_on_this_machine_flies_missions_on_both_nodes(tmp_path):
    ray = pytest.importorskip("ray", reason="Ray comes with the campaign extra (and the test extra)")
    from ray.cluster_utils import Cluster

    from executive.campaign.engines import RayEngine
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        engine = RayEngine(cluster.address)
        assert engine.workers == 2
        jobs = [((n, 1.0), tmp_path / f"{n:04d}") for n in range(1, 5)]
        got = dict(engine.map(fleet_mission, jobs))
        engine.close()
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert sorted(got) == [folder for _, folder in jobs]
    assert len({r["node"] for r in got.values()}) == 2, [r["node"] for r in got.values()]
    for folder, record in got.items():
        # run in a folder of the node's own, its files brought back here and its paths made ours
        assert record["folder"] == str(folder), record
        assert json.loads((folder / "summary.json").read_text())["mission"] == record["mission"]
        assert (folder / "alpha" / "flight.jsonl").exists()
