"""Where a campaign's flights run: a local pool of worker processes (the default, no extra dependency), or Ray
(on this machine, or a running cluster), which comes with the ``campaign`` extra.

Both run the same function, :func:`fly_one`, on a flight's spec; each flight is flown on the stepped clock in
the worker's own process. Results come back as flights finish. A Ray worker may be another machine: there the
flight is flown into a folder of its own, and its files come back with its record to be written into the
campaign's folder here.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from multiprocessing import get_context
from pathlib import Path
from typing import Any

from executive.campaign.flight import RESULT, CampaignMission, Target, fly
from executive.campaign.schedule import FlightSpec
from executive.tree import quiet_ticks

KEPT = ("mission.yaml", "pois.csv", "flight.jsonl", "flight.tlog", "stderr.txt", "sitl-faults.jsonl", "result.json")


def fly_one(mission: CampaignMission, spec: FlightSpec, folder: str | None, personality: str = "ardupilot",
            target: Target | None = None) -> dict[str, Any]:
    """One flight into ``folder`` (None: a temporary folder, its files returned in the record's ``files``)."""
    quiet_ticks.install()  # py_trees less its unread debug lines: the same flight, an eighth less CPU
    if folder is not None:
        return fly(mission, spec, Path(folder), personality, target)
    with tempfile.TemporaryDirectory(prefix="bt-exec-flight-") as tmp:
        record = fly(mission, spec, Path(tmp), personality, target)
        record["files"] = {name: (Path(tmp) / name).read_bytes() for name in KEPT if (Path(tmp) / name).exists()}
        return record


class LocalPool:
    """``workers`` processes on this machine (spawned: a fresh interpreter each, never a fork of this one)."""

    name = "local pool"

    def __init__(self, workers: int) -> None:
        self.workers = workers

    def run(self, mission: Any, specs: Sequence[Any], folders: Sequence[Path], personality: str = "ardupilot",
            target: Any = None, function: Callable[..., dict[str, Any]] = fly_one) -> Iterator[dict[str, Any]]:
        """``function(mission, spec, folder, personality, target)`` for each spec (a flight's, :func:`fly_one`, or
        a fleet mission's, executive.campaign.fleet_campaign.fly_mission), as each finishes."""
        with ProcessPoolExecutor(self.workers, mp_context=get_context("spawn")) as pool:
            pending: set[Future[dict[str, Any]]] = set()
            queue = list(zip(specs, folders))
            while queue or pending:
                while queue and len(pending) < 2 * self.workers:
                    spec, folder = queue.pop(0)
                    pending.add(pool.submit(function, mission, spec, str(folder), personality, target))
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    yield future.result()


class RayEngine:
    """Ray: ``address`` None starts Ray on this machine (``num_cpus`` of it), else joins that cluster
    (``ray start --head`` on one machine, ``ray start --address HEAD:6379`` on the others)."""

    name = "Ray"

    def __init__(self, address: str | None, num_cpus: int | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise RuntimeError("--ray needs Ray: .venv/bin/pip install -e '.[campaign]'") from None
        self._ray = ray
        self.address = address
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"address": address} if address else {"num_cpus": num_cpus}
            root = str(Path(__file__).resolve().parent.parent.parent)
            ray.init(**kwargs, include_dashboard=False, log_to_driver=False, configure_logging=False,
                     runtime_env={"env_vars": {"PYTHONPATH": root, "PYTHONHASHSEED": "0"}})
        self.workers = int(ray.cluster_resources().get("CPU", 1))

    def run(self, mission: Any, specs: Sequence[Any], folders: Sequence[Path], personality: str = "ardupilot",
            target: Any = None, function: Callable[..., dict[str, Any]] = fly_one) -> Iterator[dict[str, Any]]:
        """As LocalPool.run; on a cluster, ``function`` given no folder returns the files in the record's
        ``files`` (name -> bytes), which come back into the campaign's folder."""
        ray = self._ray
        remote = ray.remote(num_cpus=1)(function)
        where = {}
        for spec, folder in zip(specs, folders):
            # On this machine's own Ray the worker writes the folder itself; on a cluster the files come back.
            into = str(folder) if self.address is None else None
            where[remote.remote(mission, spec, into, personality, target)] = folder
        pending = list(where)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                record = ray.get(ref)
                files = record.pop("files", None)
                if files is not None:
                    folder = where[ref]
                    folder.mkdir(parents=True, exist_ok=True)
                    for name, data in files.items():
                        (folder / name).parent.mkdir(parents=True, exist_ok=True)
                        (folder / name).write_bytes(data)
                    record["command"] = record["command"].replace(record["folder"], str(folder))
                    record["folder"] = str(folder)
                    (folder / RESULT).write_text(json.dumps(record, indent=1) + "\n")
                yield record

    def close(self) -> None:
        if self.address is None:
            self._ray.shutdown()
