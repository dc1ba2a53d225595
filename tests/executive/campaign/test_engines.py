"""Fleet campaigns on a Ray cluster: two nodes on this machine (ray.cluster_utils.Cluster), each mission run in a
folder of its node's own and its run folder brought back into the campaign's, as on machines of their own."""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest


def fleet_mission(campaign: dict[str, Any], spec: int, folder: str | None, personality: str = "",
                  target: Any = None) -> dict[str, Any]:
    """A stand-in for a fleet mission (fleet_campaign.fly_mission's signature): a run folder's files, subfolders
    too, and the node it ran on; with no folder, its files in the record (as fly_mission returns them)."""
    import ray
    node = ray.get_runtime_context().get_node_id()
    time.sleep(campaign["seconds"])

    def fly(run: Path) -> dict[str, Any]:
        (run / "coordinator.jsonl").write_text(json.dumps({"kind": "summary", "mission": spec}) + "\n")
        (run / "sitl" / "vehicle-1").mkdir(parents=True, exist_ok=True)
        (run / "sitl" / "vehicle-1" / "arducopter.log").write_text(f"mission {spec}\n")
        (run / "summary.json").write_text(json.dumps({"mission": spec, "exit_code": 0}))
        return {"mission": {"number": spec}, "node": node, "folder": str(run),
                "command": f"bt-exec campaign FLEET.yaml --only {spec} -o {run}"}

    if folder is not None:
        return fly(Path(folder))
    with tempfile.TemporaryDirectory() as tmp:
        record = fly(Path(tmp))
        record["files"] = {str(p.relative_to(tmp)): p.read_bytes() for p in Path(tmp).rglob("*") if p.is_file()}
        return record


@pytest.mark.slow
@pytest.mark.timeout(240)
def test_a_two_node_ray_cluster_on_this_machine_flies_fleet_missions_on_both_nodes(tmp_path):
    ray = pytest.importorskip("ray", reason="Ray comes with the campaign extra (and the test extra)")
    from ray.cluster_utils import Cluster

    from executive.campaign.engines import RayEngine
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        engine = RayEngine(cluster.address)
        assert engine.workers == 2
        folders = [tmp_path / "missions" / f"{n:06d}" for n in range(1, 5)]
        records = list(engine.run({"seconds": 1.0}, [1, 2, 3, 4], folders, function=fleet_mission))
        engine.close()
    finally:
        ray.shutdown()
        cluster.shutdown()
    assert sorted(r["mission"]["number"] for r in records) == [1, 2, 3, 4]
    assert len({r["node"] for r in records}) == 2, [r["node"] for r in records]
    for r in records:
        here = folders[r["mission"]["number"] - 1]
        # flown in a folder of its node's own: its files came back here, its paths made ours
        assert r["folder"] == str(here) and r["command"].endswith(f"-o {here}"), r
        assert json.loads((here / "summary.json").read_text())["mission"] == r["mission"]["number"]
        assert (here / "sitl" / "vehicle-1" / "arducopter.log").read_text() == f"mission {r['mission']['number']}\n"
        assert json.loads((here / "result.json").read_text())["folder"] == str(here)
